// The CUDA holdout: the hand-computed cases of tests/core/holdout_test.cpp (working in comments)
// on the GPU, then every random suite against the CPU deep_holdout in chunks of one row, of
// about 1,000 samples and whole, with a holdout whose data window is shifted, and the identity
// for an empty holdout. Sample counts, Z, ZBack and ids exactly; other values to 1e-5.
#include "cuda/holdout_cuda.h"
#include "holdout_layout_pvt.h"
#include "random_suites.h"
#include "require_cuda.h"
#include "test_support.h"

#include <fpc/holdout.h>

#include <gtest/gtest.h>

#include <string>
#include <utility>
#include <vector>

using namespace fpc;
using fpc_test::make_deep;

namespace {

constexpr double k_tol = 1e-6;
constexpr fpc_test::Tolerance k_tolerance{1e-5, 1e-5};
const Exec k_cuda{Backend::Cuda, 1};

const std::vector<ChannelSpec> k_main = {{"R", PixelType::Float},
                                         {"A", PixelType::Float},
                                         {"Z", PixelType::Float},
                                         {"ZBack", PixelType::Float}};
const std::vector<ChannelSpec> k_hold = {
    {"A", PixelType::Float}, {"Z", PixelType::Float}, {"ZBack", PixelType::Float}};

/// The reference flatten of `deep`: alpha and R of pixel 0.
std::pair<double, double> flat_ar(const DeepImage& deep)
{
    const FlatImage flat = fpc_test::reference_of(deep);
    return {flat.floats(flat.find_channel("A"))[0], flat.floats(flat.find_channel("R"))[0]};
}

DeepImage gpu_holdout(const std::vector<fpc_test::PixelSamples>& main,
                      const std::vector<fpc_test::PixelSamples>& holdout)
{
    return deep_holdout(make_deep(k_main, main), make_deep(k_hold, holdout), k_cuda);
}

} // namespace

TEST(CudaHoldout, TwoMainSamplesAttenuateAsTheirComposite)
{
    FPC_REQUIRE_CUDA();
    // Main points at 5 (alpha 0.5, R 0.4) and 6 (alpha 0.5, R 0.2) behind a holdout point at 2
    // of alpha 0.5: flat A 0.375, R 0.25; held-out alphas 0.5 * 0.5 = 0.25 and
    // 0.25 * 0.5 / (1 - 0.25) = 1/6. The holdout sample is not in the output.
    const DeepImage out = gpu_holdout({{{0.4, 0.5, 5, 5}, {0.2, 0.5, 6, 6}}}, {{{0.5, 2, 2}}});
    ASSERT_EQ(out.samples_in_pixel(0), 2u);
    EXPECT_NEAR(out.floats(1)[0], 0.25, k_tol);
    EXPECT_NEAR(out.floats(1)[1], 1.0 / 6.0, k_tol);
    const auto [a, r] = flat_ar(out);
    EXPECT_NEAR(a, 0.375, k_tol);
    EXPECT_NEAR(r, 0.25, k_tol);
}

TEST(CudaHoldout, VolumePartlyInFrontAttenuatesPartly)
{
    FPC_REQUIRE_CUDA();
    // An opaque main point at 5 (R 1) inside a holdout volume [0, 10) of alpha 0.75: the part
    // in front, [0, 5), has alpha 1 - 0.25^0.5 = 0.5, so A = R = 0.5.
    const auto [a, r] = flat_ar(gpu_holdout({{{1.0, 1.0, 5, 5}}}, {{{0.75, 0, 10}}}));
    EXPECT_NEAR(a, 0.5, k_tol);
    EXPECT_NEAR(r, 0.5, k_tol);
}

TEST(CudaHoldout, SeveralSemiTransparentHoldoutSamplesAccumulate)
{
    FPC_REQUIRE_CUDA();
    // Holdout points at 1, 2, 3 of alpha 0.5 in front of an opaque main point: 0.5^3 = 0.125.
    const auto [a, r] =
        flat_ar(gpu_holdout({{{1.0, 1.0, 5, 5}}}, {{{0.5, 3, 3}, {0.5, 1, 1}, {0.5, 2, 2}}}));
    EXPECT_NEAR(a, 0.125, k_tol);
    EXPECT_NEAR(r, 0.125, k_tol);
}

TEST(CudaHoldout, CoincidentHoldoutTakesItsShare)
{
    FPC_REQUIRE_CUDA();
    // Main (alpha 0.5, R 0.4) and holdout (alpha 0.5) points at one depth merge to 0.75; the
    // main share of alpha is 0.75 * ln 2 / (2 ln 2) = 0.375, of R 0.75 / (2 ln 2) * 0.4 *
    // (ln 2 / 0.5) = 0.3.
    const auto [a, r] = flat_ar(gpu_holdout({{{0.4, 0.5, 5, 5}}}, {{{0.5, 5, 5}}}));
    EXPECT_NEAR(a, 0.375, k_tol);
    EXPECT_NEAR(r, 0.3, k_tol);
}

TEST(CudaHoldout, BehindTheMainImageChangesNothing)
{
    FPC_REQUIRE_CUDA();
    const DeepImage m = make_deep(k_main, {{{0.4, 0.5, 5, 5}, {0.1, 0.25, 1, 3}}});
    const auto [a0, r0] = flat_ar(m);
    const auto [a1, r1] = flat_ar(deep_holdout(m, make_deep(k_hold, {{{0.9, 7, 9}}}), k_cuda));
    EXPECT_NEAR(a1, a0, k_tol);
    EXPECT_NEAR(r1, r0, k_tol);
}

namespace {
class CudaHoldoutSuite : public ::testing::TestWithParam<fpc_test::RandomSuite> {};
} // namespace

TEST_P(CudaHoldoutSuite, EqualsCpuInEveryChunking)
{
    FPC_REQUIRE_CUDA();
    const fpc_test::RandomDeepOptions o = GetParam().options;
    const DeepImage m = fpc_test::random_deep(o);
    for (int shift : {0, 5}) {
        fpc_test::RandomDeepOptions ho = o;
        ho.seed = o.seed + 500;
        ho.xmin += shift; // pixels of the main image outside the holdout's window are copied
        const DeepImage h = fpc_test::random_deep(ho);
        const DeepImage cpu = deep_holdout(m, h, Exec{Backend::Cpu, 2});
        const detail::HoldoutLayout layout = detail::make_holdout_layout(m, h);
        for (uint64_t chunk : {uint64_t(1), uint64_t(997), cuda::kTidyChunkSamples}) {
            const DeepImage gpu = cuda::deep_holdout(m, h, layout, chunk);
            EXPECT_EQ(gpu.state(), cpu.state());
            EXPECT_TRUE(fpc_test::deep_near(gpu, cpu, k_tolerance))
                << "holdout shifted by " << shift << ", chunks of " << chunk << " samples";
        }
    }
}

TEST_P(CudaHoldoutSuite, EmptyHoldoutIsTheIdentity)
{
    FPC_REQUIRE_CUDA();
    const DeepImage m = fpc_test::random_deep(GetParam().options);
    DeepImage empty(m.data_window(), m.display_window(),
                    make_channel_table({{"A", PixelType::Float}, {"Z", PixelType::Float}}));
    const std::vector<uint32_t> none(size_t(m.pixel_count()), 0);
    empty.set_sample_counts(none.data());
    EXPECT_TRUE(fpc_test::deep_near(deep_holdout(m, empty, k_cuda), m, {}));
}

INSTANTIATE_TEST_SUITE_P(Random, CudaHoldoutSuite, ::testing::ValuesIn(fpc_test::random_suites()),
                         [](const ::testing::TestParamInfo<fpc_test::RandomSuite>& param) {
                             return std::string(param.param.name);
                         });
