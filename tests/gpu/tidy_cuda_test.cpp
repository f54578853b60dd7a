// The CUDA tidy: hand-computed cases (working in comments, as in tests/core/tidy_test.cpp) on the
// GPU, then every random suite (a 10,000-sample pixel among them) against the CPU tidy and
// tidy_reference, with and without pruning, in chunks of one row, of about 1,000 samples and
// whole. Sample counts, Z, ZBack and ids exactly; other values to 1e-5 (the CPU and the GPU
// round the same double sums to float; only log1p/expm1 differ in the last bits).
#include "cuda/tidy_cuda.h"
#include "random_suites.h"
#include "require_cuda.h"
#include "test_support.h"
#include "tidy_layout_pvt.h"

#include <fpc/error.h>
#include <fpc/flatten_reference.h>
#include <fpc/tidy.h>

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

using namespace fpc;
using fpc_test::make_deep;

namespace {

constexpr double k_tol = 1e-6;
constexpr fpc_test::Tolerance k_tolerance{1e-5, 1e-5};
const Exec k_cuda{Backend::Cuda, 1};

const std::vector<ChannelSpec> k_razbi = {{"R", PixelType::Float},
                                          {"A", PixelType::Float},
                                          {"Z", PixelType::Float},
                                          {"ZBack", PixelType::Float},
                                          {"id", PixelType::Uint}};

double value(const DeepImage& image, int x, uint32_t k, const char* name)
{
    const int c = image.find_channel(name);
    EXPECT_GE(c, 0) << name;
    const uint64_t i = image.offsets()[image.pixel_index(x, 0)] + k;
    return image.channels()[c].type == PixelType::Uint ? double(image.uints(c)[i])
                                                       : double(image.floats(c)[i]);
}

void expect_samples(const DeepImage& t, int x, const std::vector<std::vector<double>>& expected)
{
    ASSERT_EQ(t.samples_in_pixel(t.pixel_index(x, 0)), expected.size()) << "pixel " << x;
    const char* names[5] = {"R", "A", "Z", "ZBack", "id"};
    for (uint32_t k = 0; k < expected.size(); ++k)
        for (int c = 0; c < 5; ++c)
            EXPECT_NEAR(value(t, x, k, names[c]), expected[k][size_t(c)], k_tol)
                << "pixel " << x << " sample " << k << " " << names[c];
}

} // namespace

TEST(CudaTidy, VolumeSplitByPoint)
{
    FPC_REQUIRE_CUDA();
    // A volume [0, 4) of alpha 0.75 and colour 0.6 (id 1), a point at 2 of alpha 0.5 (id 2).
    // Halves of the volume: alpha 1 - (1 - 0.75)^0.5 = 0.5, colour 0.6 * 0.5 / 0.75 = 0.4.
    const DeepImage t =
        tidy(make_deep(k_razbi, {{{0.25, 0.5, 2, 2, 2}, {0.6, 0.75, 0, 4, 1}}}), {}, k_cuda);
    EXPECT_EQ(t.state(), DeepState::Tidy);
    expect_samples(t, 0, {{0.4, 0.5, 0, 2, 1}, {0.25, 0.5, 2, 2, 2}, {0.4, 0.5, 2, 4, 1}});
}

TEST(CudaTidy, CoincidentPointsMergeAndIdsComeFromTheFirstVisible)
{
    FPC_REQUIRE_CUDA();
    // Pixel 0: alphas 0.5 and 0.5, colours 0.25 and 0.5 (ids 3, 4): a = 0.75,
    // c = 0.75 / (2 ln 2) * (0.25 + 0.5) * 2 ln 2 = 0.5625, id 3.
    // Pixel 1: alpha 0 colour 0.1 (id 5), then alpha 0.5 colour 0.25 (id 6): a = 0.5,
    // c = 0.5 / ln 2 * (0.1 * 1 + 0.25 * 2 ln 2) = 0.05 / ln 2 + 0.25; id of the visible one, 6.
    // Pixel 2: opaque points (0.2, 0.6) with one of alpha 0.5: a = 1, c = the mean 0.4, id 7.
    const DeepImage t =
        tidy(make_deep(k_razbi, {{{0.25, 0.5, 1, 1, 3}, {0.5, 0.5, 1, 1, 4}},
                                 {{0.1, 0.0, 1, 1, 5}, {0.25, 0.5, 1, 1, 6}},
                                 {{0.2, 1.0, 1, 1, 7}, {0.3, 0.5, 1, 1, 8}, {0.6, 1.0, 1, 1, 9}}}),
             {}, k_cuda);
    expect_samples(t, 0, {{0.5625, 0.75, 1, 1, 3}});
    expect_samples(t, 1, {{0.05 / std::log(2.0) + 0.25, 0.5, 1, 1, 6}});
    expect_samples(t, 2, {{0.4, 1.0, 1, 1, 7}});
    EXPECT_EQ(value(t, 2, 0, "A"), 1.0); // exactly opaque
}

TEST(CudaTidy, SortsAndWritesPointsWithZBackEqualToZ)
{
    FPC_REQUIRE_CUDA();
    // Stored 5 (id 1), 3 (id 2; ZBack 1 < Z: a point at 3), 4 (id 3): order 3, 4, 5.
    const DeepImage t =
        tidy(make_deep(k_razbi, {{{0.1, 0.5, 5, 5, 1}, {0.2, 0.5, 3, 1, 2}, {0.3, 0.5, 4, 4, 3}}}),
             {}, k_cuda);
    expect_samples(t, 0, {{0.2, 0.5, 3, 3, 2}, {0.3, 0.5, 4, 4, 3}, {0.1, 0.5, 5, 5, 1}});
}

TEST(CudaTidy, PartiallyOverlappingVolumes)
{
    FPC_REQUIRE_CUDA();
    // v1 [0, 2) alpha 0.75 colour 0.3, v2 [1, 3) alpha 0.75 colour 0.6: halves of alpha 0.5 and
    // colours 0.2 and 0.4; [1, 2) merges two halves: a = 0.75, c = 0.75 * 0.6 = 0.45 (its id
    // from v1, the first in sorted order).
    const DeepImage t =
        tidy(make_deep(k_razbi, {{{0.6, 0.75, 1, 3, 2}, {0.3, 0.75, 0, 2, 1}}}), {}, k_cuda);
    expect_samples(t, 0, {{0.2, 0.5, 0, 1, 1}, {0.45, 0.75, 1, 2, 1}, {0.4, 0.5, 2, 3, 2}});
}

TEST(CudaTidy, Prunes)
{
    FPC_REQUIRE_CUDA();
    // Pixel 0: alpha 0 and colour 0 (dropped as transparent), alpha 0 colour 0.1 (emits: kept),
    // 0.5. Pixel 1: 0.5, opaque, 0.3: the last is occluded. Pixel 2: three of alpha 0.5,
    // accumulated 0.5, 0.75, 0.875: a threshold of 0.7 keeps two.
    const DeepImage src =
        make_deep(k_razbi, {{{0.0, 0.0, 1, 1, 1}, {0.1, 0.0, 2, 2, 2}, {0.3, 0.5, 3, 3, 3}},
                            {{0.1, 0.5, 1, 1, 1}, {0.2, 1.0, 2, 2, 2}, {0.3, 0.3, 3, 3, 3}},
                            {{0.1, 0.5, 1, 1, 1}, {0.2, 0.5, 2, 2, 2}, {0.3, 0.5, 3, 3, 3}}});
    TidyOptions o;
    o.prune_transparent = true;
    DeepImage t = tidy(src, o, k_cuda);
    EXPECT_EQ(t.samples_in_pixel(0), 2u);
    EXPECT_EQ(value(t, 0, 0, "Z"), 2.0);
    EXPECT_EQ(t.samples_in_pixel(1), 3u);
    o.prune_occluded = true;
    t = tidy(src, o, k_cuda);
    EXPECT_EQ(t.samples_in_pixel(1), 2u);
    EXPECT_EQ(t.samples_in_pixel(2), 3u);
    o.occluded_threshold = 0.7f;
    t = tidy(src, o, k_cuda);
    EXPECT_EQ(t.samples_in_pixel(0), 2u);
    EXPECT_EQ(t.samples_in_pixel(1), 2u);
    EXPECT_EQ(t.samples_in_pixel(2), 2u);
    expect_samples(t, 2, {{0.1, 0.5, 1, 1, 1}, {0.2, 0.5, 2, 2, 2}});
}

TEST(CudaTidy, EmptyImageAndNoAlpha)
{
    FPC_REQUIRE_CUDA();
    const DeepImage empty = make_deep(k_razbi, {{}, {}});
    const DeepImage t = tidy(empty, {}, k_cuda);
    EXPECT_EQ(t.sample_count(), 0u);
    EXPECT_EQ(t.state(), DeepState::Tidy);
    EXPECT_THROW(tidy(make_deep({{"Z", PixelType::Float}}, {{{1}}}), {}, k_cuda), Error);
}

namespace {
class CudaTidySuite : public ::testing::TestWithParam<fpc_test::RandomSuite> {};
} // namespace

TEST_P(CudaTidySuite, EqualsCpuAndReferenceInEveryChunking)
{
    FPC_REQUIRE_CUDA();
    const DeepImage src = fpc_test::random_deep(GetParam().options);
    const detail::TidyLayout layout = detail::make_tidy_layout(src);
    TidyOptions pruned;
    pruned.prune_transparent = true;
    pruned.prune_occluded = true;
    TidyOptions threshold = pruned;
    threshold.occluded_threshold = 0.9f;
    for (const TidyOptions& o : {TidyOptions{}, pruned, threshold}) {
        const DeepImage cpu = tidy(src, o, Exec{Backend::Cpu, 2});
        const std::string what = std::string("prune ") + (o.prune_occluded ? "on" : "off") +
                                 ", threshold " + std::to_string(o.occluded_threshold);
        if (o.occluded_threshold == 1.0f) {
            EXPECT_TRUE(fpc_test::deep_near(cpu, tidy_reference(src, o), k_tolerance)) << what;
        }
        for (uint64_t chunk : {uint64_t(1), uint64_t(997), cuda::kTidyChunkSamples}) {
            const DeepImage gpu = cuda::tidy(src, layout, o, chunk);
            EXPECT_EQ(gpu.state(), DeepState::Tidy);
            EXPECT_TRUE(fpc_test::deep_near(gpu, cpu, k_tolerance))
                << what << ", chunks of " << chunk << " samples";
        }
    }
}

TEST_P(CudaTidySuite, IsIdempotentBitForBit)
{
    FPC_REQUIRE_CUDA();
    const DeepImage once = tidy(fpc_test::random_deep(GetParam().options), {}, k_cuda);
    EXPECT_TRUE(fpc_test::deep_near(tidy(once, {}, k_cuda), once, {}));
}

INSTANTIATE_TEST_SUITE_P(Random, CudaTidySuite, ::testing::ValuesIn(fpc_test::random_suites()),
                         [](const ::testing::TestParamInfo<fpc_test::RandomSuite>& param) {
                             return std::string(param.param.name);
                         });
