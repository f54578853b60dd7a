// deep_merge(): hand-built cases for windows, channel unions, missing channels and alphas, and
// the laws: merging is concatenation (checked sample by sample against the inputs), N inputs
// at once equal nested merges, flatten(merge(a, b)) == flatten(merge(b, a)).
#include "random_suites.h"
#include "test_support.h"

#include <fpc/deep_merge.h>
#include <fpc/error.h>
#include <fpc/flatten.h>

#include <gtest/gtest.h>

#include <string>
#include <vector>

using namespace fpc;
using fpc_test::make_deep;

namespace {

/// Value of channel `name` in sample k of pixel (x, 0).
double value(const DeepImage& image, int x, uint32_t k, const char* name)
{
    const int c = image.find_channel(name);
    EXPECT_GE(c, 0) << name;
    const uint64_t i = image.offsets()[image.pixel_index(x, 0)] + k;
    return image.channels()[c].type == PixelType::Uint ? double(image.uints(c)[i])
                                                       : double(image.floats(c)[i]);
}

template <class F> Error error_of(F f)
{
    try {
        f();
    } catch (const Error& e) {
        return e;
    }
    ADD_FAILURE() << "expected an error";
    return Error(ErrorCode::InvalidArgument, "");
}

} // namespace

TEST(DeepMerge, UnionOfWindowsAndChannels)
{
    // a covers x = 0..1 with R A Z (half R); b covers x = 1..2 with G A Z ZBack id and a float R.
    const DeepImage a =
        make_deep({{"R", PixelType::Half}, {"A", PixelType::Half}, {"Z", PixelType::Float}},
                  {{{0.1, 0.5, 1}}, {{0.2, 0.5, 2}}});
    const DeepImage b = make_deep({{"G", PixelType::Float},
                                   {"A", PixelType::Float},
                                   {"Z", PixelType::Float},
                                   {"ZBack", PixelType::Float},
                                   {"id", PixelType::Uint},
                                   {"R", PixelType::Float}},
                                  {{{0.3, 0.25, 3, 4, 9, 0.7}, {0.4, 0.25, 5, 5, 8, 0.6}}, {}}, 1);
    const DeepImage m = deep_merge({&a, &b});
    EXPECT_EQ(m.data_window(), (Box2i{0, 0, 2, 0}));
    EXPECT_EQ(m.state(), DeepState::Messy);
    std::vector<std::string> names;
    for (const Channel& c : m.channels())
        names.push_back(c.name);
    EXPECT_EQ(names, (std::vector<std::string>{"R", "A", "Z", "G", "ZBack", "id"}));
    EXPECT_EQ(m.channels()[0].type, PixelType::Float); // half and float give float
    EXPECT_EQ(m.channels()[5].type, PixelType::Uint);
    ASSERT_EQ(m.samples_in_pixel(0), 1u);
    ASSERT_EQ(m.samples_in_pixel(1), 3u); // a's one, then b's two
    ASSERT_EQ(m.samples_in_pixel(2), 0u);
    // a's sample at x = 1: G and id read 0, ZBack reads its Z.
    EXPECT_NEAR(value(m, 1, 0, "R"), 0.2, 1e-3);
    EXPECT_EQ(value(m, 1, 0, "G"), 0.0);
    EXPECT_EQ(value(m, 1, 0, "ZBack"), 2.0);
    EXPECT_EQ(value(m, 1, 0, "id"), 0.0);
    EXPECT_NEAR(value(m, 1, 1, "R"), 0.7, 1e-6);
    EXPECT_NEAR(value(m, 1, 1, "G"), 0.3, 1e-6);
    EXPECT_EQ(value(m, 1, 1, "ZBack"), 4.0);
    EXPECT_EQ(value(m, 1, 2, "id"), 8.0);
}

TEST(DeepMerge, MissingAlphaFallsBackAsTheColourWould)
{
    // a has per-channel alphas; b only A. In the union R composites with AR, which b reads
    // from its A; b's diffuse.R composites with diffuse.A, which b reads from its base A.
    const DeepImage a = make_deep({{"R", PixelType::Float},
                                   {"A", PixelType::Float},
                                   {"AR", PixelType::Float},
                                   {"diffuse.R", PixelType::Float},
                                   {"diffuse.A", PixelType::Float}},
                                  {{{0.1, 0.2, 0.3, 0.4, 0.5}}});
    const DeepImage b = make_deep(
        {{"R", PixelType::Float}, {"A", PixelType::Float}, {"diffuse.R", PixelType::Float}},
        {{{0.25, 0.75, 0.125}}});
    const DeepImage m = deep_merge({&a, &b});
    EXPECT_EQ(value(m, 0, 1, "AR"), 0.75);
    EXPECT_EQ(value(m, 0, 1, "diffuse.A"), 0.75);
    EXPECT_EQ(value(m, 0, 1, "A"), 0.75);
    // RenderMan spelling: a missing AR reads RA.
    const DeepImage c =
        make_deep({{"R", PixelType::Float}, {"A", PixelType::Float}, {"RA", PixelType::Float}},
                  {{{0.25, 0.75, 0.5}}});
    EXPECT_EQ(value(deep_merge({&a, &c}), 0, 1, "AR"), 0.5);
}

TEST(DeepMerge, InputWithoutAlphaIsAnErrorUnlessOneIsSupplied)
{
    const DeepImage a =
        make_deep({{"R", PixelType::Float}, {"A", PixelType::Float}}, {{{0.1, 0.5}}});
    const DeepImage b = make_deep({{"R", PixelType::Float}, {"Z", PixelType::Float}}, {{{0.3, 2}}});
    MergeOptions o;
    o.names = {"\"a.exr\"", "\"b.exr\" part 0"};
    const Error e = error_of([&] { deep_merge({&a, &b}, o); });
    EXPECT_EQ(e.code(), ErrorCode::MissingChannel);
    EXPECT_EQ(std::string(e.what()),
              "deep_merge: \"b.exr\" part 0 has no alpha channel (supply one with the missing "
              "alpha option)");
    o.missing_alpha = 1.0f;
    const DeepImage m = deep_merge({&a, &b}, o);
    EXPECT_EQ(value(m, 0, 1, "A"), 1.0);
    EXPECT_NEAR(value(m, 0, 1, "R"), 0.3, 1e-6);
}

TEST(DeepMerge, ColourWithoutItsAlphaIsAnError)
{
    // b has an alpha, but only diffuse.A: its R would composite with A, which it cannot supply.
    const DeepImage a =
        make_deep({{"R", PixelType::Float}, {"A", PixelType::Float}}, {{{0.1, 0.5}}});
    const DeepImage b =
        make_deep({{"R", PixelType::Float}, {"diffuse.A", PixelType::Float}}, {{{0.3, 0.5}}});
    const Error e = error_of([&] { deep_merge({&a, &b}); });
    EXPECT_EQ(e.code(), ErrorCode::MissingChannel);
    EXPECT_EQ(std::string(e.what()), "deep_merge: input 1 has channel \"R\" but no alpha for it "
                                     "(no \"A\" or an alpha it falls back to)");
    // An input with no colour in a group reads that group's missing alpha as 0.
    const DeepImage c = make_deep({{"diffuse.A", PixelType::Float}}, {{{0.5}}});
    EXPECT_EQ(value(deep_merge({&a, &c}), 0, 1, "A"), 0.0);
}

TEST(DeepMerge, ArgumentErrors)
{
    const DeepImage a = make_deep({{"id", PixelType::Uint}, {"A", PixelType::Float}}, {{{1, 0.5}}});
    const DeepImage b =
        make_deep({{"id", PixelType::Float}, {"A", PixelType::Float}}, {{{1, 0.5}}});
    EXPECT_EQ(error_of([&] { deep_merge({&a, &b}); }).code(), ErrorCode::InvalidArgument);
    EXPECT_EQ(error_of([&] { deep_merge({}); }).code(), ErrorCode::InvalidArgument);
    EXPECT_EQ(error_of([&] { deep_merge({&a, nullptr}); }).code(), ErrorCode::InvalidArgument);
}

namespace {

/// Checks m against the concatenation of the inputs, sample by sample, by direct indexing.
void expect_concatenation(const DeepImage& m, const std::vector<const DeepImage*>& inputs)
{
    const Box2i& w = m.data_window();
    int64_t mismatches = 0;
    for (int y = w.ymin; y <= w.ymax; ++y) {
        for (int x = w.xmin; x <= w.xmax; ++x) {
            uint64_t out = m.offsets()[m.pixel_index(x, y)];
            for (const DeepImage* in : inputs) {
                if (!in->data_window().contains(x, y))
                    continue;
                const int64_t p = in->pixel_index(x, y);
                for (uint64_t i = in->offsets()[p]; i < in->offsets()[p + 1]; ++i, ++out) {
                    for (int c = 0; c < in->channel_count(); ++c) {
                        const int mc = m.find_channel(in->channels()[c].name);
                        const bool uints = in->channels()[c].type == PixelType::Uint;
                        const bool same = uints ? in->uints(c)[i] == m.uints(mc)[out]
                                                : in->floats(c)[i] == m.floats(mc)[out];
                        mismatches += same ? 0 : 1;
                    }
                }
            }
            EXPECT_EQ(out, m.offsets()[m.pixel_index(x, y) + 1]) << "pixel " << x << ", " << y;
        }
    }
    EXPECT_EQ(mismatches, 0);
}

fpc_test::RandomDeepOptions shifted(fpc_test::RandomDeepOptions o, uint64_t seed, int dx, int dy)
{
    o.seed = seed;
    o.xmin += dx;
    o.ymin += dy;
    return o;
}

class DeepMergeSuite : public ::testing::TestWithParam<fpc_test::RandomSuite> {};

constexpr fpc_test::Tolerance k_tolerance{1e-5, 1e-5};

} // namespace

TEST_P(DeepMergeSuite, IsConcatenationInOnePass)
{
    const fpc_test::RandomDeepOptions o = GetParam().options;
    const DeepImage a = fpc_test::random_deep(o);
    const DeepImage b = fpc_test::random_deep(shifted(o, o.seed + 1000, 5, -3));
    const DeepImage c = fpc_test::random_deep(shifted(o, o.seed + 2000, -7, 2));
    const DeepImage m = deep_merge({&a, &b, &c}, {}, Exec{Backend::Cpu, 2});
    expect_concatenation(m, {&a, &b, &c});
    const DeepImage ab = deep_merge({&a, &b});
    EXPECT_TRUE(fpc_test::deep_near(deep_merge({&ab, &c}), m, {}));
}

TEST_P(DeepMergeSuite, FlattenDoesNotDependOnInputOrder)
{
    const fpc_test::RandomDeepOptions o = GetParam().options;
    const DeepImage a = fpc_test::random_deep(o);
    const DeepImage b = fpc_test::random_deep(shifted(o, o.seed + 1000, 3, 1));
    const FlatImage ab = fpc_test::reference_of(deep_merge({&a, &b}));
    const FlatImage ba = fpc_test::reference_of(deep_merge({&b, &a}));
    // Ids are left out: at an exact tie of depths the first visible sample is the first input's.
    std::vector<std::string> channels;
    for (const Channel& c : ab.channels())
        if (c.role != ChannelRole::Id)
            channels.push_back(c.name);
    EXPECT_TRUE(fpc_test::flat_near(ba, ab, k_tolerance, channels));
    // And the fast flatten agrees with the reference on the merged image.
    FlatImage fast = make_flat_image(deep_merge({&a, &b}));
    flatten(fast, deep_merge({&a, &b}), {}, Exec{Backend::Cpu, 2});
    EXPECT_TRUE(fpc_test::flat_near(fast, ab, k_tolerance));
}

TEST_P(DeepMergeSuite, MergeWithAnEmptyImageChangesNothing)
{
    const DeepImage a = fpc_test::random_deep(GetParam().options);
    DeepImage empty(a.data_window(), a.display_window(), a.channels());
    const std::vector<uint32_t> none(size_t(a.pixel_count()), 0);
    empty.set_sample_counts(none.data());
    EXPECT_TRUE(fpc_test::deep_near(deep_merge({&empty, &a}), a, {}));
}

INSTANTIATE_TEST_SUITE_P(Random, DeepMergeSuite, ::testing::ValuesIn(fpc_test::random_suites()),
                         [](const ::testing::TestParamInfo<fpc_test::RandomSuite>& suite) {
                             return std::string(suite.param.name);
                         });
