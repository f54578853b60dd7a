// tidy(): hand-computed cases (SPEC.md sections 2 and 3, working in comments), the fast sweep
// against the literal tidy_reference, the laws (idempotent, flatten(tidy(x)) == flatten(x)),
// pruning and its bound, the written deepImageState, and OpenImageIO's tidy (deep_merge with an
// empty image) where OIIO is right (anchors.md 1.3-1.4).
#include "random_suites.h"
#include "test_support.h"

#include <fpc/deep_merge.h>
#include <fpc/error.h>
#include <fpc/exr_reader.h>
#include <fpc/exr_writer.h>
#include <fpc/flatten.h>
#include <fpc/flatten_reference.h>
#include <fpc/tidy.h>

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

using namespace fpc;
using fpc_test::make_deep;
using fpc_test::RandomSuite;

namespace {

constexpr double k_tol = 1e-6;
const double k_ln2 = std::log(2.0);

/// Values of sample k of pixel x (row 0) in channel `name`.
double value(const DeepImage& image, int x, uint32_t k, const char* name)
{
    const int c = image.find_channel(name);
    EXPECT_GE(c, 0) << name;
    const uint64_t i = image.offsets()[image.pixel_index(x, 0)] + k;
    return image.channels()[c].type == PixelType::Uint ? double(image.uints(c)[i])
                                                       : double(image.floats(c)[i]);
}

/// tidy on the CPU and tidy_reference agree on the structure and to float rounding.
/// The three samples of pixel 0 of `t`, channels R, A, Z, ZBack, id, against `expected`.
void expect_three_samples(const DeepImage& t, const double (&expected)[3][5])
{
    const char* names[5] = {"R", "A", "Z", "ZBack", "id"};
    for (uint32_t k = 0; k < 3; ++k)
        for (int c = 0; c < 5; ++c)
            EXPECT_NEAR(value(t, 0, k, names[c]), expected[k][c], k_tol)
                << "sample " << k << " " << names[c];
}

void expect_both(const DeepImage& src, const TidyOptions& options = {})
{
    EXPECT_TRUE(fpc_test::deep_near(tidy(src, options, Exec{Backend::Cpu, 2}),
                                    tidy_reference(src, options), {1e-6, 1e-6}));
}

const std::vector<ChannelSpec> k_razbi = {{"R", PixelType::Float},
                                          {"A", PixelType::Float},
                                          {"Z", PixelType::Float},
                                          {"ZBack", PixelType::Float},
                                          {"id", PixelType::Uint}};

} // namespace

TEST(Tidy, VolumeSplitByPoint)
{
    // A volume [0, 4) of alpha 0.75 and colour 0.6 (id 1), a point at 2 of alpha 0.5 (id 2).
    // Halves of the volume: alpha 1 - (1 - 0.75)^0.5 = 0.5, colour 0.6 * 0.5 / 0.75 = 0.4.
    const DeepImage src = make_deep(k_razbi, {{{0.25, 0.5, 2, 2, 2}, {0.6, 0.75, 0, 4, 1}}});
    const DeepImage t = tidy(src);
    EXPECT_EQ(t.state(), DeepState::Tidy);
    ASSERT_EQ(t.samples_in_pixel(0), 3u);
    const double expected[3][5] = {{0.4, 0.5, 0, 2, 1}, {0.25, 0.5, 2, 2, 2}, {0.4, 0.5, 2, 4, 1}};
    expect_three_samples(t, expected);
    expect_both(src);
}

TEST(Tidy, CoincidentPointsMergeAndIdsComeFromTheFirstVisible)
{
    // Pixel 0: alphas 0.5 and 0.5, colours 0.25 and 0.5 (ids 3, 4). a = 0.5 + 0.5 - 0.25 = 0.75;
    // u = ln 2 each, v = u / a = 2 ln 2, w = 0.75 / (2 ln 2):
    // c = w * (0.25 * 2 ln 2 + 0.5 * 2 ln 2) = 0.75 * 0.75 = 0.5625. Id: the first, 3.
    // Pixel 1: alpha 0 colour 0.1 (id 5), then alpha 0.5 colour 0.25 (id 6). a = 0.5; u = 0 and
    // ln 2; v = 1 and 2 ln 2; w = 0.5 / ln 2: c = 0.05 / ln 2 + 0.25. Id: the visible one, 6.
    // Pixel 2: opaque coincident points (0.2 and 0.6) with one of alpha 0.5: a = 1, c = 0.4.
    const DeepImage src =
        make_deep(k_razbi, {{{0.25, 0.5, 1, 1, 3}, {0.5, 0.5, 1, 1, 4}},
                            {{0.1, 0.0, 1, 1, 5}, {0.25, 0.5, 1, 1, 6}},
                            {{0.2, 1.0, 1, 1, 7}, {0.3, 0.5, 1, 1, 8}, {0.6, 1.0, 1, 1, 9}}});
    const DeepImage t = tidy(src);
    for (int x = 0; x < 3; ++x)
        ASSERT_EQ(t.samples_in_pixel(x), 1u) << x;
    EXPECT_NEAR(value(t, 0, 0, "A"), 0.75, k_tol);
    EXPECT_NEAR(value(t, 0, 0, "R"), 0.5625, k_tol);
    EXPECT_EQ(value(t, 0, 0, "id"), 3.0);
    EXPECT_NEAR(value(t, 1, 0, "A"), 0.5, k_tol);
    EXPECT_NEAR(value(t, 1, 0, "R"), 0.05 / k_ln2 + 0.25, k_tol);
    EXPECT_EQ(value(t, 1, 0, "id"), 6.0);
    EXPECT_EQ(value(t, 2, 0, "A"), 1.0);
    EXPECT_NEAR(value(t, 2, 0, "R"), 0.4, k_tol);
    EXPECT_EQ(value(t, 2, 0, "id"), 7.0);
    expect_both(src);
}

TEST(Tidy, SortsAndWritesPointsWithZBackEqualToZ)
{
    // Stored 5 (id 1), 3 (id 2; ZBack 1 < Z: a point at 3), 4 (id 3): tidy order 3, 4, 5 with
    // ids 2, 3, 1 and ZBack = Z.
    const DeepImage src =
        make_deep(k_razbi, {{{0.1, 0.5, 5, 5, 1}, {0.2, 0.5, 3, 1, 2}, {0.3, 0.5, 4, 4, 3}}});
    const DeepImage t = tidy(src);
    ASSERT_EQ(t.samples_in_pixel(0), 3u);
    const double ids[3] = {2, 3, 1};
    for (uint32_t k = 0; k < 3; ++k) {
        EXPECT_EQ(value(t, 0, k, "Z"), 3.0 + k);
        EXPECT_EQ(value(t, 0, k, "ZBack"), 3.0 + k);
        EXPECT_EQ(value(t, 0, k, "id"), ids[k]);
    }
}

TEST(Tidy, PartiallyOverlappingVolumes)
{
    // v1 [0, 2) alpha 0.75 colour 0.3, v2 [1, 3) alpha 0.75 colour 0.6. Halves have alpha 0.5
    // (u = ln 2) and colours 0.2 and 0.4. [1, 2) merges two halves: a = 0.75,
    // v = ln 2 / 0.5 each, w = 0.75 / (2 ln 2):
    // c = w * (0.2 * 2 ln 2 + 0.4 * 2 ln 2) = 0.75 * 0.6 = 0.45.
    const DeepImage src = make_deep(k_razbi, {{{0.6, 0.75, 1, 3, 2}, {0.3, 0.75, 0, 2, 1}}});
    const DeepImage t = tidy(src);
    ASSERT_EQ(t.samples_in_pixel(0), 3u);
    const double expected[3][5] = {{0.2, 0.5, 0, 1, 1}, {0.45, 0.75, 1, 2, 1}, {0.4, 0.5, 2, 3, 2}};
    expect_three_samples(t, expected);
    expect_both(src);
}

TEST(Tidy, PrunesTransparentSamplesExactly)
{
    // Alpha 0 and colour 0: dropped. Alpha 0 with colour 0.1 emits: kept.
    const DeepImage src =
        make_deep(k_razbi, {{{0.0, 0.0, 1, 1, 1}, {0.1, 0.0, 2, 2, 2}, {0.3, 0.5, 3, 3, 3}}});
    TidyOptions o;
    o.prune_transparent = true;
    const DeepImage t = tidy(src, o);
    ASSERT_EQ(t.samples_in_pixel(0), 2u);
    EXPECT_EQ(value(t, 0, 0, "Z"), 2.0);
    EXPECT_EQ(value(t, 0, 1, "Z"), 3.0);
    expect_both(src, o);
}

TEST(Tidy, PrunesOccludedSamples)
{
    // Pixel 0: 0.5, then opaque, then 0.3: the last is behind an opaque sample.
    // Pixel 1: three of alpha 0.5: accumulated 0.5, 0.75, 0.875; threshold 0.7 keeps two.
    const DeepImage src =
        make_deep(k_razbi, {{{0.1, 0.5, 1, 1, 1}, {0.2, 1.0, 2, 2, 2}, {0.3, 0.3, 3, 3, 3}},
                            {{0.1, 0.5, 1, 1, 1}, {0.2, 0.5, 2, 2, 2}, {0.3, 0.5, 3, 3, 3}}});
    TidyOptions o;
    o.prune_occluded = true;
    DeepImage t = tidy(src, o);
    EXPECT_EQ(t.samples_in_pixel(0), 2u);
    EXPECT_EQ(t.samples_in_pixel(1), 3u);
    expect_both(src, o);
    o.occluded_threshold = 0.7f;
    t = tidy(src, o);
    EXPECT_EQ(t.samples_in_pixel(0), 2u);
    EXPECT_EQ(t.samples_in_pixel(1), 2u);
    // The dropped sample would have added (1 - 0.75) * 0.3 = 0.075 <= (1 - 0.7) * 0.3 to R.
    const FlatImage pruned = fpc_test::reference_of(t);
    const FlatImage full = fpc_test::reference_of(src);
    const int r = full.find_channel("R");
    EXPECT_NEAR(full.floats(r)[1] - pruned.floats(r)[1], 0.075, k_tol);
    expect_both(src, o);
}

TEST(Tidy, Errors)
{
    const DeepImage no_alpha =
        make_deep({{"Z", PixelType::Float}, {"id", PixelType::Uint}}, {{{1, 1}}});
    try {
        tidy(no_alpha);
        FAIL() << "expected an error";
    } catch (const Error& e) {
        EXPECT_EQ(e.code(), ErrorCode::MissingChannel);
    }
    TidyOptions o;
    o.occluded_threshold = 0.0f;
    try {
        tidy(make_deep(k_razbi, {{}}), o);
        FAIL() << "expected an error";
    } catch (const Error& e) {
        EXPECT_EQ(e.code(), ErrorCode::InvalidArgument);
    }
}

TEST(Tidy, WritesDeepImageStateTidy)
{
    const std::string dir = fpc_test::scratch_dir("tidy_state");
    const DeepImage src = make_deep(k_razbi, {{{0.1, 0.5, 5, 5, 1}, {0.2, 0.5, 3, 4, 2}}});
    write_deep_exr(dir + "/tidy.exr", tidy(src));
    DeepExrReader reader(dir + "/tidy.exr");
    EXPECT_TRUE(reader.info().has_state);
    EXPECT_EQ(reader.info().state, DeepState::Tidy);
}

namespace {

class TidySuite : public ::testing::TestWithParam<RandomSuite> {};

constexpr fpc_test::Tolerance k_tolerance{1e-5, 1e-5};

} // namespace

TEST_P(TidySuite, EqualsReference)
{
    const DeepImage src = fpc_test::random_deep(GetParam().options);
    EXPECT_TRUE(fpc_test::deep_near(tidy(src), tidy_reference(src), k_tolerance));
    TidyOptions o;
    o.prune_transparent = true;
    o.prune_occluded = true;
    EXPECT_TRUE(fpc_test::deep_near(tidy(src, o), tidy_reference(src, o), k_tolerance));
}

TEST_P(TidySuite, IsIdempotent)
{
    const DeepImage once = tidy(fpc_test::random_deep(GetParam().options));
    EXPECT_TRUE(fpc_test::deep_near(tidy(once), once, {}));
}

TEST_P(TidySuite, FlattenOfTidyEqualsFlatten)
{
    const DeepImage src = fpc_test::random_deep(GetParam().options);
    const DeepImage tidied = tidy(src);
    for (ZMode mode : {ZMode::Front, ZMode::Opaque, ZMode::Filtered}) {
        FlattenOptions o;
        o.z_mode = mode;
        FlatImage ref = make_flat_image(src, o);
        flatten_reference(ref, src, o);
        FlatImage got = make_flat_image(tidied, o);
        flatten(got, tidied, o, Exec{Backend::Cpu, 2});
        EXPECT_TRUE(fpc_test::flat_near(got, ref, k_tolerance)) << to_string(mode);
    }
    // Exact pruning changes no composite, front or opaque output.
    TidyOptions prune;
    prune.prune_transparent = true;
    prune.prune_occluded = true;
    EXPECT_TRUE(fpc_test::flat_near(fpc_test::reference_of(tidy(src, prune)),
                                    fpc_test::reference_of(src), k_tolerance));
}

INSTANTIATE_TEST_SUITE_P(Random, TidySuite, ::testing::ValuesIn(fpc_test::random_suites()),
                         [](const ::testing::TestParamInfo<RandomSuite>& suite) {
                             return std::string(suite.param.name);
                         });

namespace {

/// src with every half channel stored as float, so that OIIO works on the same floats.
DeepImage as_float(const DeepImage& src)
{
    std::vector<ChannelSpec> specs;
    for (const Channel& c : src.channels())
        specs.push_back({c.name, c.type == PixelType::Uint ? PixelType::Uint : PixelType::Float});
    DeepImage out(src.data_window(), src.display_window(), make_channel_table(specs));
    std::vector<uint32_t> counts(size_t(src.pixel_count()));
    for (int64_t p = 0; p < src.pixel_count(); ++p)
        counts[size_t(p)] = src.samples_in_pixel(p);
    out.set_sample_counts(counts.data());
    for (int c = 0; c < src.channel_count(); ++c) {
        if (src.channels()[c].type == PixelType::Uint)
            std::copy_n(src.uints(c), src.sample_count(), out.uints(c));
        else
            std::copy_n(src.floats(c), src.sample_count(), out.floats(c));
    }
    return out;
}

} // namespace

TEST(TidyAgainstOiio, DeepMergeOfTwoImages)
{
    // OIIO has no tidy of its own: its deep_merge tidies the concatenation of two images (and
    // only where both have samples, hence no empty pixels here). Where OIIO 2.4 is right: one
    // alpha (A), no opaque samples (its merge rounds opacity away), and volume samples only, so
    // that no point shares a Z with a volume piece (its sort breaks Z ties by Z instead of
    // ZBack, and merge_overlaps merges only neighbours).
    fpc_test::RandomDeepOptions o;
    o.width = 24;
    o.height = 16;
    o.mean_samples = 4;
    o.empty_fraction = 0.0;
    o.volume_fraction = 1.0;
    o.coincident_fraction = 0.2;
    o.opaque_fraction = 0.0;
    o.seed = 401;
    const DeepImage a = as_float(fpc_test::random_deep(o));
    o.seed = 402;
    const DeepImage b = as_float(fpc_test::random_deep(o));
    const std::string dir = fpc_test::scratch_dir("tidy_oiio");
    write_deep_exr(dir + "/a.exr", a);
    write_deep_exr(dir + "/b.exr", b);

    OIIO::ImageBuf ia(dir + "/a.exr");
    OIIO::ImageBuf ib(dir + "/b.exr");
    ASSERT_TRUE(ia.read(0, 0, true)) << ia.geterror();
    ASSERT_TRUE(ib.read(0, 0, true)) << ib.geterror();
    OIIO::ImageBuf merged;
    ASSERT_TRUE(OIIO::ImageBufAlgo::deep_merge(merged, ia, ib, false)) << merged.geterror();
    ASSERT_TRUE(merged.write(dir + "/oiio.exr")) << merged.geterror();
    const DeepImage oiio = DeepExrReader(dir + "/oiio.exr").read_all();

    const DeepImage ra = DeepExrReader(dir + "/a.exr").read_all();
    const DeepImage rb = DeepExrReader(dir + "/b.exr").read_all();
    EXPECT_TRUE(fpc_test::deep_near(tidy(deep_merge({&ra, &rb})), oiio, {2e-5, 1e-4}));
}
