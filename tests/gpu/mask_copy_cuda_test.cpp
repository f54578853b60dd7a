// OpenDCX's mask and flag channels (deepabuf.sp1/sp2, deepmeta.flags) through the CUDA tidy and
// holdout: bit patterns, copied from each piece's id sample and never weighted, as on the CPU
// (tests/core/subpixel_mask_test.cpp). The CPU tests' hand case on the GPU, then random masked
// images (NaN and infinity patterns among the bits) against the CPU: mask bits exactly, the
// other values to 1e-5, in chunks of one sample, about 1,000 and whole. Skips where no CUDA
// device is usable.
#include "cuda/holdout_cuda.h"
#include "cuda/tidy_cuda.h"
#include "holdout_layout_pvt.h"
#include "random_deep.h"
#include "require_cuda.h"
#include "subpixel_samples.h"
#include "test_support.h"
#include "tidy_layout_pvt.h"

#include <fpc/holdout.h>
#include <fpc/subpixel_mask.h>
#include <fpc/tidy.h>

#include <gtest/gtest.h>

#include <cmath>
#include <string>

using namespace fpc;

namespace {

constexpr fpc_test::Tolerance k_tolerance{1e-5, 1e-5};
const Exec k_cuda{Backend::Cuda, 1};
const Exec k_cpu{Backend::Cpu, 2};
const uint64_t k_chunks[] = {1, 997, cuda::kTidyChunkSamples};

/// The hand case's holdout: one sample of alpha 0.5 at Z 0.5, in front of both main samples.
DeepImage half_holdout()
{
    const Box2i w{0, 0, 0, 0};
    DeepImage holdout(w, w, make_channel_table({{"A"}, {"Z"}}));
    const uint32_t count = 1;
    holdout.set_sample_counts(&count);
    holdout.floats(0)[0] = 0.5f;
    holdout.floats(1)[0] = 0.5f;
    return holdout;
}

/// A random image with ids, two alpha groups, volumes, coincident and unsorted samples, zero
/// alphas, and random mask and flag bits.
DeepImage random_masked(uint64_t seed)
{
    fpc_test::RandomDeepOptions o;
    o.width = 23;
    o.height = 17;
    o.seed = seed;
    o.ids = true;
    o.alphas = fpc_test::Alphas::Layered;
    o.zero_alpha_fraction = 0.2;
    return fpc_test::with_random_masks(fpc_test::random_deep(o), seed + 100);
}

} // namespace

TEST(CudaMaskCopy, TidyCopiesMaskBitsFromTheSourceSample)
{
    FPC_REQUIRE_CUDA();
    const DeepImage src = fpc_test::masked_volume_and_point();
    const DeepImage out = tidy(src, {}, k_cuda);
    ASSERT_EQ(out.sample_count(), 3u); // volume 1..2, point at 2, volume 2..3
    const float* z = out.floats(out.find_channel("Z"));
    const float* zback = out.floats(out.find_channel("ZBack"));
    for (uint64_t i = 0; i < out.sample_count(); ++i) {
        const uint64_t from = z[i] == zback[i] ? 1 : 0; // the point is the only zero-length one
        EXPECT_TRUE(fpc_test::same_mask_bits(out, i, src, from));
    }
    // The split volume pieces carry alpha 1 - sqrt(0.5) each (half the extent of alpha 0.5).
    EXPECT_NEAR(out.floats(out.find_channel("A"))[0], 1.0 - std::sqrt(0.5), 1e-6);
}

TEST(CudaMaskCopy, FlattenOfTidyEqualsFlattenOfMaskedImage)
{
    FPC_REQUIRE_CUDA();
    const DeepImage src = fpc_test::masked_volume_and_point();
    const FlatImage direct = flatten_subpixel_masks(src, {}, {}, k_cpu);
    const FlatImage tidied = flatten_subpixel_masks(tidy(src, {}, k_cuda), {}, {}, k_cpu);
    for (const char* name : {"R", "G", "B", "A"}) {
        const int c = direct.find_channel(name);
        ASSERT_GE(c, 0) << name;
        EXPECT_NEAR(tidied.floats(tidied.find_channel(name))[0], direct.floats(c)[0], 1e-6) << name;
    }
}

TEST(CudaMaskCopy, HoldoutLeavesMaskBitsUnchanged)
{
    FPC_REQUIRE_CUDA();
    const DeepImage src = fpc_test::masked_volume_and_point();
    const DeepImage out = deep_holdout(src, half_holdout(), k_cuda);
    ASSERT_EQ(out.sample_count(), 3u); // the volume is split at the point, as by tidy
    const float* z = out.floats(out.find_channel("Z"));
    const float* zback = out.floats(out.find_channel("ZBack"));
    for (uint64_t i = 0; i < out.sample_count(); ++i) {
        const bool point = z[i] == zback[i];
        EXPECT_TRUE(fpc_test::same_mask_bits(out, i, src, point ? 1 : 0));
        if (point) {
            // Behind the holdout (0.5) and the front volume piece (alpha v = 1 - sqrt(0.5)) the
            // point is seen through t = 0.5 * sqrt(0.5); the held-out samples in front keep
            // alpha 0.5 * v, so its blue is t / (1 - 0.5 * v) = sqrt(2) - 1.
            EXPECT_NEAR(out.floats(out.find_channel("B"))[i], std::sqrt(2.0) - 1.0, 1e-6);
        }
    }
}

TEST(CudaMaskCopy, TidyOfRandomMaskedImagesEqualsTheCpuBitForBit)
{
    FPC_REQUIRE_CUDA();
    TidyOptions pruned;
    pruned.prune_transparent = true;
    pruned.prune_occluded = true;
    for (uint64_t seed : {3u, 4u}) {
        const DeepImage src = random_masked(seed);
        ASSERT_TRUE(has_subpixel_masks(src.channels()));
        const detail::TidyLayout layout = detail::make_tidy_layout(src);
        for (const TidyOptions& o : {TidyOptions{}, pruned}) {
            const DeepImage cpu = tidy(src, o, k_cpu);
            for (uint64_t chunk : k_chunks) {
                const DeepImage gpu = cuda::tidy(src, layout, o, chunk);
                const std::string what = "seed " + std::to_string(seed) + ", prune " +
                                         (o.prune_occluded ? "on" : "off") + ", chunks of " +
                                         std::to_string(chunk);
                EXPECT_TRUE(fpc_test::mask_bits_equal(gpu, cpu)) << what;
                EXPECT_TRUE(fpc_test::deep_near(gpu, cpu, k_tolerance)) << what;
            }
        }
    }
}

TEST(CudaMaskCopy, HoldoutOfRandomMaskedImagesEqualsTheCpuBitForBit)
{
    FPC_REQUIRE_CUDA();
    for (uint64_t seed : {5u, 6u}) {
        const DeepImage main = random_masked(seed);
        fpc_test::RandomDeepOptions ho;
        ho.width = 23;
        ho.height = 17;
        ho.seed = seed + 500;
        ho.xmin = 3; // main pixels outside the holdout's window are copied
        const DeepImage holdout = fpc_test::random_deep(ho);
        const DeepImage cpu = deep_holdout(main, holdout, k_cpu);
        const detail::HoldoutLayout layout = detail::make_holdout_layout(main, holdout);
        for (uint64_t chunk : k_chunks) {
            const DeepImage gpu = cuda::deep_holdout(main, holdout, layout, chunk);
            const std::string what =
                "seed " + std::to_string(seed) + ", chunks of " + std::to_string(chunk);
            EXPECT_TRUE(fpc_test::mask_bits_equal(gpu, cpu)) << what;
            EXPECT_TRUE(fpc_test::deep_near(gpu, cpu, k_tolerance)) << what;
        }
    }
}
