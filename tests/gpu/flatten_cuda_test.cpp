// The CUDA flatten equals the reference flatten (SPEC.md) on every random suite, under every
// schedule, for any band split. Tolerance: |got - ref| <= 1e-5 * max(1, |ref|) for float
// channels (GPU sums run in double, outputs are float; the reference is double), exact for
// UINT ids, and NaN/Inf must match exactly. Skips cleanly where no CUDA device is usable.
#include "cuda/device.h"
#include "cuda/flatten_cuda.h"
#include "cuda/flatten_cuda_pvt.h"
#include "random_deep.h"
#include "random_suites.h"
#include "require_cuda.h"
#include "test_support.h"

#include <fpc/error.h>
#include <fpc/exec.h>
#include <fpc/flatten.h>
#include <fpc/flatten_reference.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

using namespace fpc;
using fpc_test::Alphas;
using fpc_test::RandomDeepOptions;
using fpc_test::RandomSuite;

namespace {

constexpr double k_rel = 1e-5;

/// |got - ref| <= 1e-5 * max(1, |ref|) on float channels, exact on UINT; names pixel, channel,
/// and both values of the first mismatches, plus the sample count of the pixel.
::testing::AssertionResult near_reference(const FlatImage& got, const FlatImage& ref,
                                          const DeepImage& src)
{
    std::ostringstream report;
    int64_t bad = 0;
    double worst = 0.0;
    const Box2i& w = src.data_window();
    for (int rc = 0; rc < ref.channel_count(); ++rc) {
        const Channel& ch = ref.channels()[rc];
        const int gc = got.find_channel(ch.name);
        if (gc < 0)
            return ::testing::AssertionFailure() << "no channel \"" << ch.name << "\"";
        const bool uints = ch.type == PixelType::Uint;
        for (int y = w.ymin; y <= w.ymax; ++y) {
            for (int x = w.xmin; x <= w.xmax; ++x) {
                const double r = uints ? double(ref.uints(rc)[ref.pixel_index(x, y)])
                                       : double(ref.floats(rc)[ref.pixel_index(x, y)]);
                const double g = uints ? double(got.uints(gc)[got.pixel_index(x, y)])
                                       : double(got.floats(gc)[got.pixel_index(x, y)]);
                bool ok;
                if (std::isnan(r) || std::isnan(g))
                    ok = std::isnan(r) && std::isnan(g);
                else if (std::isinf(r) || std::isinf(g) || uints)
                    ok = r == g;
                else
                    ok = std::fabs(g - r) <= k_rel * std::max(1.0, std::fabs(r));
                if (ok)
                    continue;
                if (!std::isnan(g - r))
                    worst = std::max(worst, std::fabs(g - r));
                if (bad++ < 8)
                    report << "\n  pixel (" << x << ", " << y << ") with "
                           << src.samples_in_pixel(src.pixel_index(x, y)) << " samples, channel \""
                           << ch.name << "\": ref " << r << " got " << g;
            }
        }
    }
    if (bad == 0)
        return ::testing::AssertionSuccess();
    return ::testing::AssertionFailure()
           << bad << " values differ (|d| <= 1e-5 max(1, |ref|), worst " << worst
           << "):" << report.str();
}

/// A flat image for src whose float values are NaN and ids 0xdeadbeef: unwritten outputs fail.
FlatImage poisoned_flat(const DeepImage& src, const FlattenOptions& options = {})
{
    FlatImage flat = make_flat_image(src, options);
    for (int c = 0; c < flat.channel_count(); ++c) {
        if (flat.channels()[c].type == PixelType::Uint)
            std::fill_n(flat.uints(c), flat.pixel_count(), 0xdeadbeefu);
        else
            std::fill_n(flat.floats(c), flat.pixel_count(),
                        std::numeric_limits<float>::quiet_NaN());
    }
    return flat;
}

FlatImage cuda_flatten(const DeepImage& src, Schedule schedule)
{
    FlatImage flat = poisoned_flat(src);
    FlattenOptions options;
    options.schedule = schedule;
    Exec exec;
    exec.backend = Backend::Cuda;
    flatten(flat, src, options, exec);
    return flat;
}

/// What f, with `deep`'s rows uploaded, flattens under `options` and `policy`, into a poisoned
/// image.
FlatImage run_uploaded(cuda::Flattener& f, const DeepImage& deep, const FlattenOptions& options,
                       const cuda::GpuSchedulePolicy& policy = {})
{
    f.run(options, policy);
    FlatImage flat = poisoned_flat(deep);
    f.download(flat);
    return flat;
}

/// The same under `schedule` and the default options.
FlatImage run_uploaded(cuda::Flattener& f, const DeepImage& deep, Schedule schedule,
                       const cuda::GpuSchedulePolicy& policy = {})
{
    FlattenOptions options;
    options.schedule = schedule;
    return run_uploaded(f, deep, options, policy);
}

/// Scales every alpha and colour by `factor` (premultiplication is kept): tiny alphas test the
/// precision of the accumulated transmittance.
void scale_alphas(DeepImage& image, float factor)
{
    for (int c = 0; c < image.channel_count(); ++c) {
        const ChannelRole role = image.channels()[c].role;
        if (role != ChannelRole::Alpha && role != ChannelRole::Color)
            continue;
        float* v = image.floats(c);
        for (uint64_t i = 0; i < image.sample_count(); ++i)
            v[i] *= factor;
    }
}

/// Point samples at distinct depths (every pixel "simple" once sorted), RGBA + Z, with the given
/// sample counts; shuffled pixels when `unsorted`.
DeepImage points_image(int width, int height, const std::vector<uint32_t>& counts, uint64_t seed,
                       bool unsorted, float alpha_max)
{
    const Box2i window{0, 0, width - 1, height - 1};
    DeepImage image(window, window,
                    make_channel_table({{"R", PixelType::Half},
                                        {"G", PixelType::Half},
                                        {"B", PixelType::Half},
                                        {"A", PixelType::Half},
                                        {"Z", PixelType::Float}}));
    image.set_sample_counts(counts.data());
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<float> unit(0.0f, 1.0f);
    for (int64_t p = 0; p < image.pixel_count(); ++p) {
        const uint64_t first = image.offsets()[p];
        const uint32_t n = image.samples_in_pixel(p);
        std::vector<uint32_t> rank(n);
        for (uint32_t k = 0; k < n; ++k)
            rank[k] = k;
        if (unsorted)
            std::shuffle(rank.begin(), rank.end(), rng);
        for (uint32_t k = 0; k < n; ++k) {
            const uint64_t i = first + k;
            const float a = unit(rng) * alpha_max;
            image.floats(3)[i] = a;
            for (int c = 0; c < 3; ++c)
                image.floats(c)[i] = a * unit(rng);
            image.floats(4)[i] = 1.0f + 0.001f * float(rank[k]);
        }
    }
    return image;
}

class CudaFlattenSuite : public ::testing::TestWithParam<RandomSuite> {};

std::string suite_name(const ::testing::TestParamInfo<RandomSuite>& info)
{
    return info.param.name;
}

} // namespace

TEST_P(CudaFlattenSuite, EverySchedulesEqualsReference)
{
    FPC_REQUIRE_CUDA();
    const DeepImage deep = fpc_test::random_deep(GetParam().options);
    const FlatImage ref = fpc_test::reference_of(deep);
    for (Schedule schedule : {Schedule::Pixel, Schedule::Fragment, Schedule::Auto})
        EXPECT_TRUE(near_reference(cuda_flatten(deep, schedule), ref, deep)) << to_string(schedule);
}

/// The suite's image at about 1.5 samples per non-empty pixel: bands of at most 2 samples per
/// pixel on average take the one pass under Pixel and Auto (shallow_pvt.cuh) and are classified
/// pixel by pixel in the statistics pass under Fragment, not in tiles.
TEST_P(CudaFlattenSuite, ShallowBandsEqualReference)
{
    FPC_REQUIRE_CUDA();
    RandomDeepOptions o = GetParam().options;
    o.mean_samples = 1.5;
    const DeepImage deep = fpc_test::random_deep(o);
    if (o.big_pixel_samples == 0) {
        ASSERT_LE(deep.sample_count(), 2 * uint64_t(deep.pixel_count()));
    }
    const FlatImage ref = fpc_test::reference_of(deep);
    for (Schedule schedule : {Schedule::Pixel, Schedule::Fragment, Schedule::Auto})
        EXPECT_TRUE(near_reference(cuda_flatten(deep, schedule), ref, deep)) << to_string(schedule);
}

namespace {

/// Runs the suite's image under every schedule with `policy` (its one passes off) and compares
/// each with the reference: how a chunk is classified must not change the result.
void expect_reference_when_classified(const DeepImage& deep, cuda::GpuSchedulePolicy policy)
{
    const FlatImage ref = fpc_test::reference_of(deep);
    policy.one_pass_max_mean = 0.0;
    policy.unsorted_one_pass_max_mean = 0.0;
    policy.small_one_pass_max_pixels = 0;
    policy.deep_one_pass = false;
    cuda::Flattener& f = cuda::thread_flattener();
    f.upload(deep, deep.data_window().ymin, deep.data_window().ymax);
    for (Schedule schedule : {Schedule::Pixel, Schedule::Fragment, Schedule::Auto}) {
        const FlatImage flat = run_uploaded(f, deep, schedule, policy);
        EXPECT_TRUE(near_reference(flat, ref, deep)) << to_string(schedule);
        EXPECT_EQ(f.stats().one_pass_pixels, 0) << f.stats();
    }
}

} // namespace

/// The suite's image with every chunk classified pixel by pixel in the statistics pass (a
/// `classify_max_mean` above any depth), as the default does for chunks of at most 32 samples
/// per pixel: every kind of pixel through that classification.
TEST_P(CudaFlattenSuite, ClassifiedInTheStatisticsPassEqualsReference)
{
    FPC_REQUIRE_CUDA();
    cuda::GpuSchedulePolicy policy;
    policy.classify_max_mean = std::numeric_limits<double>::infinity();
    expect_reference_when_classified(fpc_test::random_deep(GetParam().options), policy);
}

/// The suite's image with every chunk classified sample-parallel in tiles (classify_kernel), as
/// the default does for chunks deeper than 32 samples per pixel: most suites are shallower.
TEST_P(CudaFlattenSuite, ClassifiedInTilesEqualsReference)
{
    FPC_REQUIRE_CUDA();
    cuda::GpuSchedulePolicy policy;
    policy.classify_max_mean = 0.0;
    expect_reference_when_classified(fpc_test::random_deep(GetParam().options), policy);
}

TEST_P(CudaFlattenSuite, BandsOfOneThreeAndSevenRowsEqualReference)
{
    FPC_REQUIRE_CUDA();
    const DeepImage deep = fpc_test::random_deep(GetParam().options);
    const FlatImage ref = fpc_test::reference_of(deep);
    const Box2i& w = deep.data_window();
    for (Schedule schedule : {Schedule::Pixel, Schedule::Fragment}) {
        for (int rows : {1, 3, 7}) {
            FlatImage banded = poisoned_flat(deep);
            FlattenOptions options;
            options.schedule = schedule;
            for (int y = w.ymin; y <= w.ymax; y += rows) {
                const DeepImage band = fpc_test::band_of(deep, y, std::min(w.ymax, y + rows - 1));
                cuda::flatten(banded, band, options);
            }
            EXPECT_TRUE(near_reference(banded, ref, deep))
                << to_string(schedule) << ", bands of " << rows << " rows";
        }
    }
}

INSTANTIATE_TEST_SUITE_P(Random, CudaFlattenSuite, ::testing::ValuesIn(fpc_test::random_suites()),
                         suite_name);

namespace {
using SuiteAndOptions = std::tuple<RandomSuite, fpc_test::OptionCase>;
class CudaFlattenOptionSuite : public ::testing::TestWithParam<SuiteAndOptions> {};
} // namespace

// Z modes, 1/Z and fill, front/min/max policies: the CUDA backend against the reference.
TEST_P(CudaFlattenOptionSuite, EverySchedulesEqualsReference)
{
    FPC_REQUIRE_CUDA();
    const DeepImage deep = fpc_test::random_deep(std::get<0>(GetParam()).options);
    FlattenOptions options = std::get<1>(GetParam()).options;
    const FlatImage ref = fpc_test::reference_of(deep, options);
    for (Schedule schedule : {Schedule::Pixel, Schedule::Fragment, Schedule::Auto}) {
        options.schedule = schedule;
        FlatImage flat = poisoned_flat(deep, options);
        flatten(flat, deep, options, Exec{Backend::Cuda, 1});
        EXPECT_TRUE(near_reference(flat, ref, deep)) << to_string(schedule);
    }
}

INSTANTIATE_TEST_SUITE_P(Random, CudaFlattenOptionSuite,
                         ::testing::Combine(::testing::ValuesIn(fpc_test::random_suites()),
                                            ::testing::ValuesIn(fpc_test::flatten_option_cases())),
                         [](const ::testing::TestParamInfo<SuiteAndOptions>& param) {
                             return std::string(std::get<0>(param.param).name) + "_" +
                                    std::get<1>(param.param).name;
                         });

TEST(CudaFlatten, DeviceResidentRunsAgreeAndReportWhatTheyFound)
{
    FPC_REQUIRE_CUDA();
    RandomDeepOptions o;
    o.seed = 201;
    o.unsorted_fraction = 1.0;
    const DeepImage deep = fpc_test::random_deep(o);
    const FlatImage ref = fpc_test::reference_of(deep);
    cuda::Flattener& f = cuda::thread_flattener();
    const Box2i& w = deep.data_window();
    f.upload(deep, w.ymin, w.ymax);
    for (int repeat = 0; repeat < 3; ++repeat) { // runs on the same upload are repeatable
        const FlatImage flat =
            run_uploaded(f, deep, repeat == 1 ? Schedule::Pixel : Schedule::Fragment);
        EXPECT_TRUE(near_reference(flat, ref, deep)) << "run " << repeat;
    }
    const cuda::GpuRunStats& st = f.stats();
    EXPECT_EQ(st.pixels, deep.pixel_count());
    EXPECT_EQ(st.samples, deep.sample_count());
    EXPECT_GT(st.unsorted_pixels, 0);
    EXPECT_GT(st.general_pixels, 0);
    EXPECT_EQ(st.schedule, Schedule::Fragment);
}

/// Auto's choice follows GpuSchedulePolicy: at a mean depth of 16, sorted chunks composite
/// pixel-parallel, and so do unsorted ones, whose sorts composite them (sort_composite_pvt.cuh),
/// PPC passing over what they leave; at 64 unsorted ones pixel-parallel too (the deep one pass);
/// chunks of too few pixels to fill the device a thread each pixel-parallel at a mean of 8 (the one
/// pass takes chunks this small to small_one_pass_max_mean), fragment-parallel at 24 (below
/// deep_pass_min_mean), pixel-parallel (the deep one pass, a warp each) at 32 unsorted and 48
/// sorted or not, and past kDeepPassSortMax unsorted (the block sorts composite the pixels the
/// deep pass leaves). Results equal the reference either way.
TEST(CudaFlatten, AutoPicksTheScheduleBySortednessDepthAndSize)
{
    FPC_REQUIRE_CUDA();
    const cuda::GpuSchedulePolicy policy;
    ASSERT_LT(policy.unsorted_pixel_max_mean, 16.0);
    ASSERT_GT(policy.unsorted_walk_min_mean, 16.0);
    ASSERT_LE(policy.unsorted_walk_min_mean, 64.0);
    ASSERT_GE(policy.unsorted_walk_max_mean, 64.0);
    ASSERT_GE(policy.pixel_max_mean, 16.0);
    ASSERT_GE(policy.pixel_max_depth, 64u);
    ASSERT_GT(policy.warp_pixel_min_mean, 8.0);
    ASSERT_LE(policy.warp_pixel_min_mean, 48.0);
    ASSERT_LE(policy.warp_pixel_min_pixels, uint64_t(64 * 32));
    ASSERT_GT(policy.warp_pixel_max_pixels, uint64_t(64 * 32));
    ASSERT_GE(policy.warp_pixel_max_depth_share * 48.0 * double(64 * 32), 48.0);
    ASSERT_GE(policy.warp_pixel_max_depth_share * 600.0 * double(64 * 32), 600.0);
    ASSERT_TRUE(policy.deep_one_pass);
    ASSERT_TRUE(policy.deep_pass(uint64_t(64 * 32), 32.0));
    ASSERT_FALSE(policy.deep_pass(uint64_t(64 * 32), 24.0));
    ASSERT_TRUE(policy.shallow_pass(uint64_t(64 * 32), 8.0));
    ASSERT_FALSE(policy.shallow_pass(uint64_t(64 * 32), 24.0));
    ASSERT_LE(48u, cuda::kDeepPassSortMax);
    ASSERT_GT(600u, cuda::kDeepPassSortMax);
    struct Case {
        int width, height;
        uint32_t depth;
        bool unsorted;
        Schedule expected;
    };
    ASSERT_GE(uint64_t(256 * 192), policy.pixel_min_pixels);
    ASSERT_LT(uint64_t(64 * 32), policy.pixel_min_pixels);
    for (const Case& c :
         {Case{256, 256, 16, false, Schedule::Pixel}, Case{256, 256, 16, true, Schedule::Pixel},
          Case{64, 32, 8, false, Schedule::Pixel}, Case{64, 32, 48, false, Schedule::Pixel},
          Case{64, 32, 48, true, Schedule::Pixel}, Case{64, 32, 32, true, Schedule::Pixel},
          Case{64, 32, 24, false, Schedule::Fragment}, Case{64, 32, 600, true, Schedule::Pixel},
          Case{256, 192, 64, true, Schedule::Pixel}}) {
        const std::vector<uint32_t> counts(size_t(c.width * c.height), c.depth);
        const DeepImage deep = points_image(c.width, c.height, counts, 409, c.unsorted, 0.2f);
        cuda::Flattener& f = cuda::thread_flattener();
        f.upload(deep, 0, c.height - 1);
        const FlatImage flat = run_uploaded(f, deep, FlattenOptions{}, policy);
        EXPECT_TRUE(near_reference(flat, fpc_test::reference_of(deep), deep));
        EXPECT_EQ(f.stats().schedule, c.expected)
            << c.width << "x" << c.height << " of " << c.depth
            << (c.unsorted ? " unsorted" : " sorted") << ", " << f.stats();
    }
}

/// Pixel-parallel chunks deep enough for the warp walk (composite_pvt.cuh) and the deep one pass
/// (deep_pass_pvt.cuh). Under the default policy a chunk of these few pixels takes the deep one
/// pass, which finishes every pixel but the one with two samples at one depth (left to the
/// general path) and unsorted ones of more than kDeepPassSortMax samples (left to the band
/// sorts; it sorts the others itself), the long one through deep_long_kernel when sorted; without
/// it, a warp per pixel in PPC when sorted; under a policy without either, sorted, a group of
/// lanes per pixel (ppc_group_lanes), and unsorted, a warp per 32 pixels (from a mean of 24 a
/// warp with an unsorted pixel composites its pixels one after another with every lane). Pixels
/// of 56-135 samples, and of 24-71 (a mean of 48), some empty, one of 2500 whose transmittance
/// underflows to 0 long before its end (alpha up to 1, so the walk stops at opacity), sorted or
/// not, with the default options (the kernels finish their pixels) and with 1/Z (they do not: no
/// one pass).
TEST(CudaFlatten, DeepWarpsWalkedTogetherEqualReference)
{
    FPC_REQUIRE_CUDA();
    const int width = 96, height = 64;
    const size_t long_pixel = 1000, tied_pixel = 2001;
    cuda::GpuSchedulePolicy ppc_warp_per_pixel, warp_per_32;
    ppc_warp_per_pixel.deep_one_pass = false;
    warp_per_32.warp_pixel_max_pixels = 0;
    const cuda::GpuSchedulePolicy policies[] = {cuda::GpuSchedulePolicy{}, ppc_warp_per_pixel,
                                                warp_per_32};
    ASSERT_FALSE(ppc_warp_per_pixel.deep_pass(uint64_t(width * height), 48.0));
    ASSERT_TRUE(ppc_warp_per_pixel.warp_per_pixel(uint64_t(width * height), 48.0, false));
    ASSERT_FALSE(ppc_warp_per_pixel.warp_per_pixel(uint64_t(width * height), 48.0, true));
    ASSERT_FALSE(warp_per_32.warp_per_pixel(uint64_t(width * height), 48.0, false));
    ASSERT_FALSE(warp_per_32.deep_pass(uint64_t(width * height), 48.0));
    for (uint32_t shallowest : {56u, 24u}) {
        std::vector<uint32_t> counts(size_t(width * height));
        for (size_t p = 0; p < counts.size(); ++p)
            counts[p] = p % 97 == 5 ? 0u : shallowest + uint32_t(p * 7919 % (shallowest + 24));
        counts[long_pixel] = 2500;
        // The pixels the deep pass finishes: all but the tied one, and when unsorted those of
        // at most kDeepPassSortMax samples but the long one (deep_long_kernel sorts none).
        auto deep_pass_pixels = [&](bool unsorted) {
            int64_t n = 0;
            for (size_t p = 0; p < counts.size(); ++p)
                n += counts[p] > 0 && p != tied_pixel &&
                     (!unsorted || (p != long_pixel && counts[p] <= cuda::kDeepPassSortMax));
            return n;
        };
        for (bool unsorted : {false, true}) {
            for (float alpha_max : {1.0f, 0.3f}) {
                DeepImage deep = points_image(width, height, counts, 77, unsorted, alpha_max);
                float* z = deep.floats(4) + deep.offsets()[tied_pixel];
                z[1] = z[0]; // a coincident pair, whatever the order
                ASSERT_GE(double(deep.sample_count()),
                          double(shallowest) * double(deep.pixel_count()));
                const double mean = double(deep.sample_count()) / double(width * height);
                ASSERT_TRUE(cuda::GpuSchedulePolicy{}.deep_pass(uint64_t(width * height), mean));
                ASSERT_GT(counts[long_pixel],
                          cuda::GpuSchedulePolicy{}.deep_pass_max_depth(deep.sample_count()));
                for (bool inverse_depth : {false, true}) {
                    FlattenOptions options;
                    options.schedule = Schedule::Pixel;
                    options.inverse_depth = inverse_depth;
                    const FlatImage ref = fpc_test::reference_of(deep, options);
                    for (const cuda::GpuSchedulePolicy& policy : policies) {
                        cuda::Flattener& f = cuda::thread_flattener();
                        f.upload(deep, 0, height - 1);
                        const FlatImage flat = run_uploaded(f, deep, options, policy);
                        EXPECT_TRUE(near_reference(flat, ref, deep))
                            << "from " << shallowest << (unsorted ? ", unsorted" : ", sorted")
                            << ", alpha up to " << alpha_max << (inverse_depth ? ", 1/Z" : "")
                            << ", " << policy;
                        const cuda::GpuRunStats& st = f.stats();
                        const bool deep_pass =
                            !inverse_depth && policy.deep_pass(uint64_t(width * height), mean);
                        EXPECT_EQ(st.one_pass_pixels, deep_pass ? deep_pass_pixels(unsorted) : 0)
                            << st << ", " << policy;
                        EXPECT_EQ(st.one_pass_sorted,
                                  deep_pass && unsorted ? deep_pass_pixels(unsorted) : 0)
                            << st << ", " << policy;
                        EXPECT_GE(st.general_pixels, 1) << st;
                    }
                }
            }
        }
    }
}

/// PPC's lane groups (ppc_group_lanes): chunks whose pixels hold about 30, 150 and 700 samples
/// on average (groups of 4, 8 and 16 lanes a pixel), of 0 or from half to one and a half times
/// the mean samples, with one pixel of 3,000 (many steps of a group), one of two samples at one
/// depth (the general path's), one whose front sample is opaque with an infinite red at its
/// back (the walk stops at opacity: no 0 * Inf); sorted, sorted but for two reversed pixels
/// (the groups read them through their order) and shuffled (a thread per pixel); under Pixel
/// without the deep passes or a warp per pixel, with the default options (the pass finishes its
/// pixels) and with 1/Z (the finish pass does). The result equals the reference, and each pixel
/// got the lanes ppc_group_lanes gives.
TEST(CudaFlatten, PpcLaneGroupsEqualReference)
{
    FPC_REQUIRE_CUDA();
    struct Case {
        int width, height;
        uint32_t mean;
    };
    cuda::GpuSchedulePolicy ppc;
    ppc.deep_one_pass = false;
    ppc.warp_pixel_max_pixels = 0;
    const size_t long_pixel = 700, tied_pixel = 901, opaque_pixel = 1203;
    const size_t reversed[] = {300, 1500};
    enum class Order { Sorted, TwoReversed, Shuffled };
    for (const Case& c : {Case{96, 64, 30}, Case{64, 64, 150}, Case{64, 32, 700}}) {
        std::vector<uint32_t> counts(size_t(c.width * c.height));
        for (size_t p = 0; p < counts.size(); ++p)
            counts[p] = p % 97 == 5 ? 0u : c.mean / 2 + uint32_t(p * 7919 % c.mean);
        counts[long_pixel] = 3000;
        for (Order order : {Order::Sorted, Order::TwoReversed, Order::Shuffled}) {
            const bool shuffled = order == Order::Shuffled;
            DeepImage deep = points_image(c.width, c.height, counts, 613, shuffled, 0.3f);
            auto z_of = [&](size_t p) { return deep.floats(4) + deep.offsets()[p]; };
            if (order == Order::TwoReversed)
                for (size_t p : reversed)
                    std::reverse(z_of(p), z_of(p) + counts[p]);
            z_of(tied_pixel)[1] = z_of(tied_pixel)[0];
            const uint64_t at = deep.offsets()[opaque_pixel];
            const float* z = z_of(opaque_pixel);
            const uint32_t n = counts[opaque_pixel];
            deep.floats(3)[at + uint64_t(std::min_element(z, z + n) - z)] = 1.0f;
            deep.floats(0)[at + uint64_t(std::max_element(z, z + n) - z)] = INFINITY;
            int64_t nonempty = 0;
            for (uint32_t k : counts)
                nonempty += k > 0;
            const uint32_t lanes =
                cuda::ppc_group_lanes(double(deep.sample_count()) / double(nonempty), shuffled);
            ASSERT_EQ(lanes, shuffled ? 1u : c.mean == 30 ? 4u : c.mean == 150 ? 8u : 16u);
            for (bool inverse_depth : {false, true}) {
                FlattenOptions options;
                options.schedule = Schedule::Pixel;
                options.inverse_depth = inverse_depth;
                const FlatImage ref = fpc_test::reference_of(deep, options);
                cuda::Flattener& f = cuda::thread_flattener();
                f.upload(deep, 0, c.height - 1);
                const FlatImage flat = run_uploaded(f, deep, options, ppc);
                EXPECT_TRUE(near_reference(flat, ref, deep))
                    << "mean " << c.mean << ", order " << int(order)
                    << (inverse_depth ? ", 1/Z" : "");
                const cuda::GpuRunStats& st = f.stats();
                EXPECT_EQ(st.ppc_lanes, lanes) << st;
                EXPECT_EQ(st.unsorted_pixels, shuffled                      ? nonempty
                                              : order == Order::TwoReversed ? 2
                                                                            : 0)
                    << st;
                EXPECT_EQ(st.general_pixels, 1) << st;
            }
        }
    }
}

TEST(CudaFlatten, EmptyImageAndImageWithoutSamples)
{
    FPC_REQUIRE_CUDA();
    RandomDeepOptions o;
    o.seed = 202;
    o.empty_fraction = 1.0;
    const DeepImage deep = fpc_test::random_deep(o);
    ASSERT_EQ(deep.sample_count(), 0u);
    const FlatImage ref = fpc_test::reference_of(deep);
    for (Schedule schedule : {Schedule::Pixel, Schedule::Fragment, Schedule::Auto})
        EXPECT_TRUE(near_reference(cuda_flatten(deep, schedule), ref, deep));
}

TEST(CudaFlatten, ColourWithoutAlphaThrowsMissingChannel)
{
    FPC_REQUIRE_CUDA();
    const Box2i window{0, 0, 1, 1};
    DeepImage deep(window, window,
                   make_channel_table({{"R", PixelType::Half}, {"Z", PixelType::Float}}));
    const uint32_t counts[4] = {1, 0, 2, 1};
    deep.set_sample_counts(counts);
    FlatImage flat = make_flat_image(deep);
    try {
        cuda::flatten(flat, deep, {});
        FAIL() << "expected Error(MissingChannel)";
    } catch (const Error& e) {
        EXPECT_EQ(e.code(), ErrorCode::MissingChannel) << e.what();
    }
}

/// Millions of samples with every feature at once.
TEST(CudaFlattenLarge, MillionsOfSamples)
{
    FPC_REQUIRE_CUDA();
    RandomDeepOptions o;
    o.seed = 301;
    o.width = 1024;
    o.height = 512;
    o.mean_samples = 6;
    o.max_samples = 200;
    o.volume_fraction = 0.2;
    o.ids = true;
    const DeepImage deep = fpc_test::random_deep(o);
    ASSERT_GT(deep.sample_count(), 2000000u);
    const FlatImage ref = fpc_test::reference_of(deep);
    for (Schedule schedule : {Schedule::Pixel, Schedule::Fragment, Schedule::Auto})
        EXPECT_TRUE(near_reference(cuda_flatten(deep, schedule), ref, deep)) << to_string(schedule);
}

/// Pixels of 1 to 100,000 samples (log-uniform), point samples at distinct depths: the simple
/// path end to end, in stored order (every sort bin) and already sorted (no sort).
void check_wide_depth_range(bool unsorted)
{
    const int width = 128, height = 8;
    std::mt19937_64 rng(unsorted ? 401 : 402);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    std::vector<uint32_t> counts(size_t(width * height));
    for (uint32_t& c : counts)
        c = uint32_t(std::pow(10.0, unit(rng) * 4.0)); // 1 .. 10,000
    counts[5] = 100000;
    counts[6] = 100000;
    counts[7] = 8192;
    counts[8] = 8193;
    counts[9] = 1024;
    counts[10] = 1025;
    counts[11] = 0;
    const DeepImage deep =
        points_image(width, height, counts, unsorted ? 403 : 404, unsorted, 0.002f);
    const FlatImage ref = fpc_test::reference_of(deep);
    for (Schedule schedule : {Schedule::Pixel, Schedule::Fragment, Schedule::Auto})
        EXPECT_TRUE(near_reference(cuda_flatten(deep, schedule), ref, deep)) << to_string(schedule);
}

/// OpenDCX mask channels are neither composited nor written (flatten.h), on the GPU as well.
TEST(CudaFlatten, MaskChannelsAreLeftOut)
{
    FPC_REQUIRE_CUDA();
    const std::vector<ChannelSpec> specs = {{"R", PixelType::Float},
                                            {"A", PixelType::Float},
                                            {"Z", PixelType::Float},
                                            {"deepabuf.sp1", PixelType::Float},
                                            {"deepabuf.sp2", PixelType::Float}};
    const double nan_bits = std::numeric_limits<double>::quiet_NaN();
    const DeepImage deep = fpc_test::make_deep(
        specs, {{{0.25, 0.5, 3.0, nan_bits, 1.0}, {0.5, 1.0, 4.0, 0.0, nan_bits}}, {}});
    const FlatImage ref = fpc_test::reference_of(deep);
    ASSERT_EQ(ref.channel_count(), 3);
    for (Schedule schedule : {Schedule::Pixel, Schedule::Fragment})
        EXPECT_TRUE(near_reference(cuda_flatten(deep, schedule), ref, deep)) << to_string(schedule);
}

/// `image` with one more channel, whose values `fill(out, index)` writes.
template <class Fill> DeepImage with_channel(const DeepImage& image, Channel extra, Fill fill)
{
    std::vector<Channel> channels = image.channels();
    channels.push_back(std::move(extra));
    DeepImage out(image.data_window(), image.display_window(), channels);
    std::vector<uint32_t> counts(size_t(image.pixel_count()));
    for (int64_t p = 0; p < image.pixel_count(); ++p)
        counts[size_t(p)] = image.samples_in_pixel(p);
    out.set_sample_counts(counts.data());
    const uint64_t n = image.sample_count();
    for (int c = 0; c < image.channel_count(); ++c) {
        if (image.channels()[c].type == PixelType::Uint)
            std::copy(image.uints(c), image.uints(c) + n, out.uints(c));
        else
            std::copy(image.floats(c), image.floats(c) + n, out.floats(c));
    }
    fill(out, image.channel_count());
    return out;
}

/// `image` with a ZBack channel equal to Z (point samples): the sorts then take (Z, ZBack) keys.
DeepImage with_point_zback(const DeepImage& image)
{
    const int z = image.find_channel("Z");
    return with_channel(
        image, {"ZBack", PixelType::Float, ChannelRole::ZBack, -1}, [&](DeepImage& out, int zback) {
            std::copy(image.floats(z), image.floats(z) + image.sample_count(), out.floats(zback));
        });
}

/// `image` with a UINT "id" channel holding each sample's stored position in its pixel, from 1.
/// A flattened id is the front sample's (SPEC.md section 4): where the front depth is tied, the
/// stored order decides, so an unstable sort shows in it.
DeepImage with_stored_positions_as_ids(const DeepImage& image)
{
    return with_channel(image, {"id", PixelType::Uint, ChannelRole::Id, -1},
                        [&](DeepImage& out, int id) {
                            for (int64_t p = 0; p < out.pixel_count(); ++p)
                                for (uint32_t k = 0; k < out.samples_in_pixel(p); ++k)
                                    out.uints(id)[out.offsets()[p] + k] = k + 1;
                        });
}

/// Unsorted pixels in every sort class, mostly of 33 to 128 samples (the warp sorts' four bins,
/// 33-48 up to 97-128), at every bin edge too and two past the block sorts (sorted together),
/// with repeated depths (stable ties, the front one among them, which the ids of stored
/// positions tell apart) in some pixels and both of those; without and with a ZBack channel
/// (32- and 64-bit keys; the two large pixels' keys without it hold their place in the list).
void check_every_sort_class(bool zback)
{
    const int width = 64, height = 16;
    std::mt19937_64 rng(405);
    std::vector<uint32_t> counts(size_t(width * height));
    const uint32_t edges[] = {0,    1,    2,    32,   33,   48,   49,   64,   65,   96,
                              97,   112,  113,  128,  129,  192,  193,  256,  257,  384,
                              385,  512,  513,  768,  769,  1024, 1025, 1536, 1537, 2048,
                              2049, 3072, 3073, 4096, 4097, 6144, 6145, 8192, 8193, 12000};
    const size_t nedges = sizeof(edges) / sizeof(edges[0]);
    for (size_t p = 0; p < counts.size(); ++p)
        counts[p] = p < nedges    ? edges[p]
                    : p % 7 == 0  ? uint32_t(2 + rng() % 31)
                    : p % 11 == 0 ? uint32_t(129 + rng() % 400)
                    : p % 61 == 0 ? uint32_t(1025 + rng() % 3000)
                                  : uint32_t(33 + rng() % 96);
    DeepImage deep = points_image(width, height, counts, 406, true, 0.05f);
    for (int64_t p = 0; p < deep.pixel_count(); ++p) // ties: equal Z, stored order decides
        if (p % 13 == 0 || counts[size_t(p)] > 8192) // past kBlockSortMax: sorted together
            for (uint64_t i = deep.offsets()[p] + 1; i < deep.offsets()[p + 1]; i += 2)
                deep.floats(4)[i] = deep.floats(4)[i - 1];
    if (zback)
        deep = with_point_zback(deep);
    deep = with_stored_positions_as_ids(deep);
    const FlatImage ref = fpc_test::reference_of(deep);
    for (Schedule schedule : {Schedule::Pixel, Schedule::Fragment})
        EXPECT_TRUE(near_reference(cuda_flatten(deep, schedule), ref, deep)) << to_string(schedule);
}

TEST(CudaFlatten, UnsortedPixelsOfEverySortClassEqualReference)
{
    FPC_REQUIRE_CUDA();
    check_every_sort_class(false);
}
TEST(CudaFlatten, UnsortedPixelsOfEverySortClassWithZBackEqualReference)
{
    FPC_REQUIRE_CUDA();
    check_every_sort_class(true);
}

/// Unsorted pixels past the block sorts (8192 samples, kBlockSortMax), which are sorted together,
/// in row 0 among short ones: every other one with every other stored sample tied with the one
/// before (stable ties, the front one among them: ids of stored positions), alphas of about
/// 2 / n so that every sample shows in the composite, with a ZBack channel or without.
void check_large_pixels(const std::vector<uint32_t>& large, bool zback, uint64_t seed)
{
    const int width = 16, height = 2;
    std::mt19937_64 rng(seed);
    std::vector<uint32_t> counts(size_t(width * height));
    for (uint32_t& c : counts)
        c = uint32_t(1 + rng() % 200);
    uint32_t longest = 0;
    for (size_t k = 0; k < large.size(); ++k) {
        counts[3 + 4 * k] = large[k];
        longest = std::max(longest, large[k]);
    }
    DeepImage deep = points_image(width, height, counts, seed + 1, true, 4.0f / float(longest));
    for (size_t k = 1; k < large.size(); k += 2)
        for (uint64_t i = deep.offsets()[3 + 4 * k] + 1; i < deep.offsets()[4 + 4 * k]; i += 2)
            deep.floats(4)[i] = deep.floats(4)[i - 1];
    if (zback)
        deep = with_point_zback(deep);
    deep = with_stored_positions_as_ids(deep);
    const FlatImage ref = fpc_test::reference_of(deep);
    for (Schedule schedule : {Schedule::Pixel, Schedule::Fragment, Schedule::Auto})
        EXPECT_TRUE(near_reference(cuda_flatten(deep, schedule), ref, deep)) << to_string(schedule);
}

/// Without ZBack one sort by (place in the list, Z): one pixel (the place takes no bits), and
/// two of 600,000 samples (past 2^20 in all: CUB's own tiles).
TEST(CudaFlatten, LargeUnsortedPixelsEqualReference)
{
    FPC_REQUIRE_CUDA();
    check_large_pixels({20000}, false, 409);
    check_large_pixels({600000, 600001}, false, 411);
}

/// With ZBack one pixel takes the depth sort alone; three take it and a second sort by their
/// place in the list (two bits).
TEST(CudaFlatten, LargeUnsortedPixelsWithZBackEqualReference)
{
    FPC_REQUIRE_CUDA();
    check_large_pixels({20000}, true, 413);
    check_large_pixels({9000, 12000, 8193}, true, 415);
}

/// Pixel p of `deep` (Z as channel 4) with an opaque sample at its median depth and an infinite
/// red in every `every`-th of its stored samples behind it: nothing behind opacity may reach
/// the sum (no 0 * Inf).
void opaque_middle_infinite_red_behind(DeepImage& deep, int64_t p, uint32_t every)
{
    const uint64_t at = deep.offsets()[p];
    const uint32_t n = deep.samples_in_pixel(p);
    const float* z = deep.floats(4) + at;
    std::vector<float> sorted(z, z + n);
    std::nth_element(sorted.begin(), sorted.begin() + n / 2, sorted.end());
    for (uint32_t k = 0; k < n; ++k) {
        if (z[k] == sorted[n / 2])
            deep.floats(3)[at + k] = 1.0f;
        else if (z[k] > sorted[n / 2] && k % every == 0)
            deep.floats(0)[at + k] = INFINITY;
    }
}

/// Shuffled pixels of the block-sorted bins (129-8192 samples) under the default options, with
/// ids of stored positions: every 9th empty, every 5th with two samples at one depth, every 11th
/// with an opaque sample in the middle of its depths and an infinite red behind it, and with a
/// ZBack channel every 7th with a volume (every 77th: a volume behind whose opaque sample red
/// is infinite, for the general path); `small` adds shuffled pixels of 2-128 samples, which
/// other sorts take, as every 6th. Their sorts composite the block-sorted pixels (but for the
/// tied ones and the volumes, which go to the general path) under Auto and Pixel, and not
/// under Fragment, and after the statistics pass the small unsorted ones too (the deep one pass
/// sorts those itself); the result equals the reference under all three, after the deep one
/// pass (or its block form) and, with it off, after the statistics pass.
void check_sort_composited(int width, int height, uint32_t most, bool small, bool zback)
{
    // The block sorts' first bin starts past kWarpSortMax (core/src/cuda/band_pvt.cuh).
    constexpr uint32_t kBlockSorted = 129;
    std::mt19937_64 rng(617 + most + small + 2 * zback);
    std::vector<uint32_t> counts(size_t(width * height));
    const uint32_t edges[] = {129,  192,  193,  256,  257,  384,  385,  512,
                              513,  768,  769,  1024, 1025, 1536, 1537, 2048,
                              2049, 3072, 3073, 4096, 4097, 6144, 6145, 8192};
    for (size_t p = 0; p < counts.size(); ++p)
        counts[p] = p % 9 == 0                   ? 0u
                    : small && p % 6 == 0        ? uint32_t(2 + rng() % 127)
                    : p % 13 == 0 && p < 26 * 13 ? std::min(most, edges[p / 13 % 24])
                                                 : kBlockSorted + uint32_t(rng() % (most - 128));
    DeepImage deep = points_image(width, height, counts, 618 + most, true, 0.02f);
    auto z_of = [&](size_t p) { return deep.floats(4) + deep.offsets()[p]; };
    int64_t block_sorted = 0, small_unsorted = 0, general = 0;
    for (size_t p = 0; p < counts.size(); ++p) {
        const uint32_t n = counts[p];
        if (n < kBlockSorted) {
            small_unsorted += !std::is_sorted(z_of(p), z_of(p) + n);
            continue;
        }
        ++block_sorted;
        if (p % 5 == 0) {
            z_of(p)[n / 2] = z_of(p)[n / 3];
            ++general;
        } else if (p % 11 == 0) {
            opaque_middle_infinite_red_behind(deep, int64_t(p), 3);
        }
    }
    if (zback) {
        deep = with_point_zback(deep);
        const int zb = deep.find_channel("ZBack");
        for (size_t p = 0; p < counts.size(); p += 7)
            if (counts[p] >= kBlockSorted && p % 5 != 0) {
                deep.floats(zb)[deep.offsets()[p] + 1] += 0.05f;
                ++general;
            }
    }
    deep = with_stored_positions_as_ids(deep);
    const FlatImage ref = fpc_test::reference_of(deep);
    // Every bin's sort composites where a block takes the largest one's shared memory (8,192
    // slots of 18 bytes at 3 colours, and 1 KiB of the kernel's own: sm_80 and sm_90 parts);
    // where it takes less, the band sorts take the bins that do not fit.
    const bool every_bin = cuda::max_shared_per_block() >= 8192 * 18 + 1024;
    cuda::GpuSchedulePolicy stats_pass;
    stats_pass.deep_one_pass = false;
    cuda::Flattener& f = cuda::thread_flattener();
    f.upload(deep, 0, height - 1);
    for (const cuda::GpuSchedulePolicy& policy : {cuda::GpuSchedulePolicy{}, stats_pass}) {
        for (Schedule schedule : {Schedule::Auto, Schedule::Pixel, Schedule::Fragment}) {
            const FlatImage flat = run_uploaded(f, deep, schedule, policy);
            EXPECT_TRUE(near_reference(flat, ref, deep)) << to_string(schedule) << ", " << policy;
            const cuda::GpuRunStats& st = f.stats();
            const int64_t composited = block_sorted + (policy.deep_one_pass ? 0 : small_unsorted);
            if (schedule == Schedule::Fragment || every_bin)
                EXPECT_EQ(st.sort_composited, schedule == Schedule::Fragment ? 0 : composited)
                    << to_string(schedule) << ", " << policy << ": " << st;
            else
                EXPECT_LE(st.sort_composited, composited) << st;
            EXPECT_EQ(st.general_pixels, general) << to_string(schedule) << ": " << st;
        }
    }
}

TEST(CudaFlatten, BlockSortedPixelsCompositedWhereSortedEqualReference)
{
    FPC_REQUIRE_CUDA();
    for (bool zback : {false, true}) {
        // 2,048 pixels: the deep one pass's window, and none past its length bound.
        check_sort_composited(64, 32, 1500, false, zback);
        check_sort_composited(64, 32, 1500, true, zback);
        // 416 pixels, of every bin up to 8192 samples: the deep pass's block form.
        check_sort_composited(32, 13, 8192, false, zback);
    }
}

/// The pixels of `deep` (Z, and ZBack when it has one) out of (Z, ZBack) order in stored order,
/// as the classification finds them, that hold point samples at distinct depths.
int64_t simple_unsorted_pixels(const DeepImage& deep)
{
    const float* z = deep.floats(deep.find_channel("Z"));
    const int zb_channel = deep.find_channel("ZBack");
    const float* zb = zb_channel >= 0 ? deep.floats(zb_channel) : z;
    int64_t pixels = 0;
    for (int64_t p = 0; p < deep.pixel_count(); ++p) {
        const uint64_t s = deep.offsets()[p], e = deep.offsets()[p + 1];
        bool unsorted = false, points = true;
        std::vector<float> depths(z + s, z + e);
        for (uint64_t i = s; i < e; ++i) {
            points = points && zb[i] <= z[i];
            if (i + 1 < e)
                unsorted = unsorted || z[i] > z[i + 1] || (z[i] == z[i + 1] && zb[i] > zb[i + 1]);
        }
        std::sort(depths.begin(), depths.end());
        const bool distinct = std::adjacent_find(depths.begin(), depths.end()) == depths.end();
        pixels += unsorted && points && distinct;
    }
    return pixels;
}

/// Pixels of the ranked (2-32 samples) and warp-sorted (33-128) sort classes, at every edge of
/// them, of a chunk that takes neither one pass (a mean of about 23 samples a pixel), every one
/// shuffled or (`few`) every third one reversed, with ids of stored positions: every 9th empty,
/// every 5th with two samples at one depth, every 11th with an opaque sample in the middle of
/// its depths and an infinite red behind it, one with -0 and +0, and with a ZBack channel every
/// 7th with a volume. Under Auto and Pixel every unsorted pixel goes to a sort that composites it,
/// which finishes every one of them but the tied ones and the volumes (the general path's), and
/// the result equals the reference under all three schedules.
void check_rank_and_warp_composited(bool few, bool zback)
{
    const int width = 64, height = 32;
    std::mt19937_64 rng(623 + few + 2 * zback);
    std::vector<uint32_t> counts(size_t(width * height));
    const uint32_t edges[] = {2, 3, 31, 32, 33, 48, 49, 64, 65, 96, 97, 127, 128};
    for (size_t p = 0; p < counts.size(); ++p)
        counts[p] = p < 13 * 3   ? edges[p / 3]
                    : p % 9 == 0 ? 0u
                    : p % 8 == 0 ? uint32_t(33 + rng() % 96)
                                 : uint32_t(1 + rng() % 32);
    DeepImage deep = points_image(width, height, counts, 624, !few, 0.1f);
    auto z_of = [&](size_t p) { return deep.floats(4) + deep.offsets()[p]; };
    int64_t general = 0;
    for (size_t p = 0; p < counts.size(); ++p) {
        const uint32_t n = counts[p];
        if (few && p % 3 == 0)
            std::reverse(z_of(p), z_of(p) + n);
        if (n < 2)
            continue;
        if (p % 5 == 0) {
            z_of(p)[n - 1] = z_of(p)[0];
            ++general;
        } else if (p % 11 == 0) {
            opaque_middle_infinite_red_behind(deep, int64_t(p), 2);
        }
    }
    size_t signed_zeros = 13 * 3; // -0 and +0: one depth, in a pixel of nothing else above
    while (counts[signed_zeros] < 2 || signed_zeros % 5 == 0 || signed_zeros % 7 == 0 ||
           signed_zeros % 11 == 0)
        ++signed_zeros;
    z_of(signed_zeros)[0] = 0.0f;
    z_of(signed_zeros)[counts[signed_zeros] - 1] = -0.0f;
    ++general;
    if (zback) {
        deep = with_point_zback(deep);
        const int zb = deep.find_channel("ZBack");
        for (size_t p = 0; p < counts.size(); p += 7)
            if (counts[p] >= 2 && p % 5 != 0) {
                deep.floats(zb)[deep.offsets()[p] + 1] += 0.0005f;
                ++general;
            }
    }
    deep = with_stored_positions_as_ids(deep);
    const cuda::GpuSchedulePolicy policy;
    const double mean = double(deep.sample_count()) / double(deep.pixel_count());
    ASSERT_FALSE(policy.shallow_pass(uint64_t(deep.pixel_count()), mean)) << mean;
    ASSERT_FALSE(policy.deep_pass(uint64_t(deep.pixel_count()), mean)) << mean;
    const int64_t simple_unsorted = simple_unsorted_pixels(deep);
    const FlatImage ref = fpc_test::reference_of(deep);
    cuda::Flattener& f = cuda::thread_flattener();
    f.upload(deep, 0, height - 1);
    for (Schedule schedule : {Schedule::Auto, Schedule::Pixel, Schedule::Fragment}) {
        const FlatImage flat = run_uploaded(f, deep, schedule, policy);
        EXPECT_TRUE(near_reference(flat, ref, deep)) << to_string(schedule);
        const cuda::GpuRunStats& st = f.stats();
        EXPECT_GT(st.unsorted_pixels, few ? 400 : 1500) << st;
        const bool composites = schedule != Schedule::Fragment;
        EXPECT_EQ(st.sort_composited, composites ? st.unsorted_pixels : 0)
            << to_string(schedule) << ": " << st;
        EXPECT_EQ(st.sort_finished, composites ? simple_unsorted : 0)
            << to_string(schedule) << ": " << st;
        EXPECT_EQ(st.general_pixels, general) << to_string(schedule) << ": " << st;
    }
}

TEST(CudaFlatten, RankedAndWarpSortedPixelsCompositedWhereSortedEqualReference)
{
    FPC_REQUIRE_CUDA();
    for (bool few : {false, true})
        for (bool zback : {false, true}) {
            SCOPED_TRACE(testing::Message() << "few " << few << ", zback " << zback);
            check_rank_and_warp_composited(few, zback);
        }
}

/// Warp-sorted pixels (33-112 samples) as every fourth pixel, between block-sorted ones of
/// 1500-1599 samples, with ties in every other sample of every eighth pixel (ids of stored
/// positions: the sorts must be stable).
TEST(CudaFlatten, UnsortedWarpSortedPixelsBesideDeepOnesEqualReference)
{
    FPC_REQUIRE_CUDA();
    const int width = 32, height = 8;
    std::mt19937_64 rng(407);
    std::vector<uint32_t> counts(size_t(width * height));
    for (size_t p = 0; p < counts.size(); ++p)
        counts[p] = p % 4 == 0 ? uint32_t(33 + rng() % 80) : uint32_t(1500 + rng() % 100);
    DeepImage deep = points_image(width, height, counts, 408, true, 0.01f);
    for (int64_t p = 0; p < deep.pixel_count(); p += 8) // ties: equal Z, stored order decides
        for (uint64_t i = deep.offsets()[p] + 1; i < deep.offsets()[p + 1]; i += 2)
            deep.floats(4)[i] = deep.floats(4)[i - 1];
    deep = with_stored_positions_as_ids(deep);
    const FlatImage ref = fpc_test::reference_of(deep);
    for (Schedule schedule : {Schedule::Pixel, Schedule::Fragment})
        EXPECT_TRUE(near_reference(cuda_flatten(deep, schedule), ref, deep)) << to_string(schedule);
}

/// A shallow band (at most 2 samples per pixel on average) under the default options, run on a
/// Flattener so that its statistics show which pixels the one pass (shallow_pvt.cuh) finished:
/// every kind it takes and every kind it leaves is here, and the result equals the reference.
/// Pixels of 0-2 samples, some of 5-32, a few longer ones and, in every 37th pixel, two samples
/// at one depth (coincident: the general path); opaque and transparent samples, and -0 beside
/// +0; with a ZBack channel, every 41st pixel holds a volume.
void check_one_pass(bool unsorted, bool zback)
{
    const int width = 96, height = 40;
    std::mt19937_64 rng(unsorted ? 411 : 412);
    std::vector<uint32_t> counts(size_t(width * height));
    for (size_t p = 0; p < counts.size(); ++p)
        counts[p] = p % 151 == 0  ? uint32_t(33 + rng() % 60)
                    : p % 47 == 0 ? uint32_t(5 + rng() % 28)
                                  : uint32_t(rng() % 3);
    DeepImage deep = points_image(width, height, counts, unsorted ? 413 : 414, unsorted, 0.3f);
    ASSERT_LE(double(deep.sample_count()),
              cuda::GpuSchedulePolicy{}.one_pass_max_mean * double(deep.pixel_count()));
    for (int64_t p = 0; p < deep.pixel_count(); p += 37)
        if (deep.samples_in_pixel(p) >= 2)
            deep.floats(4)[deep.offsets()[p] + 1] = deep.floats(4)[deep.offsets()[p]];
    // Opaque and transparent samples: every 13th pixel's first stored sample is opaque (nothing
    // behind it counts, but every depth still decides the order), every 17th's has alpha 0.
    for (int64_t p = 0; p < deep.pixel_count(); ++p)
        if (deep.samples_in_pixel(p) > 0 && (p % 13 == 0 || p % 17 == 0))
            deep.floats(3)[deep.offsets()[p]] = p % 13 == 0 ? 1.0f : 0.0f;
    // -0 and +0 in one pixel: one depth, coincident samples for the general path.
    for (int64_t p = 1; p < deep.pixel_count(); ++p) {
        if (deep.samples_in_pixel(p) >= 2 && p % 37 != 0 && p % 41 != 0) {
            deep.floats(4)[deep.offsets()[p]] = -0.0f;
            deep.floats(4)[deep.offsets()[p] + 1] = 0.0f;
            break;
        }
    }
    if (zback) {
        deep = with_point_zback(deep);
        for (int64_t p = 0; p < deep.pixel_count(); p += 41)
            if (deep.samples_in_pixel(p) > 0)
                deep.floats(5)[deep.offsets()[p]] += 0.0005f;
    }
    const FlatImage ref = fpc_test::reference_of(deep);
    cuda::Flattener& f = cuda::thread_flattener();
    f.upload(deep, 0, height - 1);
    cuda::GpuSchedulePolicy thread_per_pixel; // no warp per pixel for the few pixels left
    thread_per_pixel.warp_pixel_max_pixels = 0;
    for (Schedule schedule : {Schedule::Pixel, Schedule::Auto}) {
        const FlatImage flat = run_uploaded(f, deep, schedule, thread_per_pixel);
        EXPECT_TRUE(near_reference(flat, ref, deep)) << to_string(schedule);
        const cuda::GpuRunStats& st = f.stats();
        EXPECT_GT(st.one_pass_pixels, st.nonempty_pixels * 17 / 20) << st;
        EXPECT_LT(st.one_pass_pixels, st.nonempty_pixels) << st;
        EXPECT_GT(st.general_pixels, 0) << st;
        EXPECT_EQ(st.one_pass_sorted > 0, unsorted) << st;
        EXPECT_EQ(st.unsorted_pixels > 0, unsorted) << st;
        // Under Auto the few sorted pixels left (fewer than pixel_min_pixels) go
        // fragment-parallel, so both ways of finishing what the one pass leaves run here;
        // unsorted, the warp sorts composite them, and PPC runs for what they leave.
        EXPECT_EQ(st.schedule,
                  schedule == Schedule::Auto && !unsorted ? Schedule::Fragment : Schedule::Pixel)
            << st;
    }
}

TEST(CudaFlatten, OnePassOverShallowSortedBandsEqualsReference)
{
    FPC_REQUIRE_CUDA();
    check_one_pass(false, false);
}
TEST(CudaFlatten, OnePassOverShallowUnsortedBandsEqualsReference)
{
    FPC_REQUIRE_CUDA();
    check_one_pass(true, false);
}
TEST(CudaFlatten, OnePassOverShallowBandsWithVolumesEqualsReference)
{
    FPC_REQUIRE_CUDA();
    check_one_pass(true, true);
}

/// A 64x64 chunk of about 6 samples per pixel on average, past one_pass_max_mean, whose first
/// pixel holds `long_samples`: general, the random suites'
/// volumes and coarse depths (ties); else point samples at distinct depths. Sorted or unsorted.
DeepImage long_pixel_image(uint32_t long_samples, bool unsorted, bool general)
{
    const uint64_t seed = 430 + long_samples + (unsorted ? 1 : 0);
    if (general) {
        RandomDeepOptions o;
        o.seed = seed;
        o.mean_samples = 6;
        o.big_pixel_samples = long_samples;
        o.unsorted_fraction = unsorted ? 1.0 : 0.0;
        return fpc_test::random_deep(o);
    }
    std::mt19937_64 rng(seed);
    std::vector<uint32_t> counts(64 * 64);
    for (uint32_t& c : counts)
        c = uint32_t(rng() % 12);
    counts[0] = long_samples;
    return points_image(64, 64, counts, seed, unsorted, 0.2f);
}

/// The long pixel is longer than kThreadClassifyMax, so its warp classifies it together: in the
/// one pass's mark pass under the default policy (a chunk this small takes the one pass to
/// small_one_pass_max_mean), in the statistics pass without the one passes.
void check_long_pixel_in_shallow_chunk(uint32_t long_samples, bool unsorted, bool general)
{
    const DeepImage deep = long_pixel_image(long_samples, unsorted, general);
    const uint64_t samples = deep.sample_count(), pixels = uint64_t(deep.pixel_count());
    cuda::GpuSchedulePolicy classified;
    ASSERT_GT(double(samples), classified.one_pass_max_mean * double(pixels));
    ASSERT_LE(double(samples), classified.classify_max_mean * double(pixels));
    classified.small_one_pass_max_pixels = 0;
    classified.unsorted_one_pass_max_mean = 0.0;
    const FlatImage ref = fpc_test::reference_of(deep);
    cuda::Flattener& f = cuda::thread_flattener();
    f.upload(deep, deep.data_window().ymin, deep.data_window().ymax);
    for (const cuda::GpuSchedulePolicy& policy : {cuda::GpuSchedulePolicy{}, classified})
        for (Schedule schedule : {Schedule::Pixel, Schedule::Fragment, Schedule::Auto}) {
            const FlatImage flat = run_uploaded(f, deep, schedule, policy);
            EXPECT_TRUE(near_reference(flat, ref, deep)) << to_string(schedule) << " " << policy;
            const cuda::GpuRunStats& st = f.stats();
            EXPECT_EQ(st.max_depth, long_samples) << st;
            EXPECT_EQ(st.unsorted_pixels > 0, unsorted) << st;
            EXPECT_EQ(st.general_pixels > 0, general) << st;
            if (!general) { // the random suites' channels may need more than one pass
                EXPECT_EQ(st.one_pass_pixels > 0,
                          policy == cuda::GpuSchedulePolicy{} && schedule != Schedule::Fragment)
                    << st;
            }
        }
}

TEST(CudaFlatten, LongPixelsInShallowChunksEqualReference)
{
    FPC_REQUIRE_CUDA();
    for (uint32_t n : {65u, 97u, 2000u})
        for (bool unsorted : {false, true})
            for (bool general : {false, true}) {
                SCOPED_TRACE(testing::Message()
                             << n << " samples, unsorted " << unsorted << ", general " << general);
                check_long_pixel_in_shallow_chunk(n, unsorted, general);
            }
}

/// Sample counts of a 128x64 chunk of Figure 4's shallow input (at most 32 per pixel): 0 to
/// spread - 1 each, 0 to 32 in every 31st pixel.
std::vector<uint32_t> shallow_counts(uint64_t seed, uint32_t spread)
{
    std::mt19937_64 rng(seed);
    std::vector<uint32_t> counts(128 * 64);
    for (size_t p = 0; p < counts.size(); ++p)
        counts[p] = p % 31 == 0 ? uint32_t(rng() % 33) : uint32_t(rng() % spread);
    return counts;
}

/// Figure 4's shallow input (point samples at distinct depths, at most 32 per pixel): the one
/// pass finishes every pixel, sorted or not, and nothing runs after it. At about 1.5 samples
/// per pixel, at about 4 (the default policy's limit) and at about 16 (a warp's unsorted pixels
/// fill many of its sorting rounds).
void check_one_pass_finishes(uint32_t spread, double one_pass_max_mean)
{
    const int width = 128, height = 64;
    const std::vector<uint32_t> counts = shallow_counts(415, spread);
    cuda::GpuSchedulePolicy policy;
    policy.one_pass_max_mean = one_pass_max_mean;
    for (bool unsorted : {false, true}) {
        const DeepImage deep = points_image(width, height, counts, 416, unsorted, 0.5f);
        ASSERT_LE(double(deep.sample_count()), one_pass_max_mean * double(deep.pixel_count()));
        cuda::Flattener& f = cuda::thread_flattener();
        f.upload(deep, 0, height - 1);
        const FlatImage flat = run_uploaded(f, deep, FlattenOptions{}, policy);
        EXPECT_TRUE(near_reference(flat, fpc_test::reference_of(deep), deep));
        const cuda::GpuRunStats& st = f.stats();
        EXPECT_EQ(st.one_pass_pixels, st.nonempty_pixels) << st;
        EXPECT_EQ(st.one_pass_sorted > 0, unsorted) << st;
        EXPECT_EQ(st.unsorted_pixels + st.general_pixels, 0) << st;
    }
}

TEST(CudaFlatten, OnePassFinishesEverySimpleShallowPixel)
{
    FPC_REQUIRE_CUDA();
    check_one_pass_finishes(3, 2.0);
    check_one_pass_finishes(8, cuda::GpuSchedulePolicy{}.one_pass_max_mean);
    check_one_pass_finishes(33, 32.0);
}

/// Figure 4's input (point samples at distinct depths, at most 32 per pixel) of about 8 samples
/// per pixel, past one_pass_max_mean: as a large chunk (small_one_pass_max_pixels 0), mostly
/// unsorted, it takes the one pass after the statistics pass, which finishes every pixel, and
/// sorted it does not; as the small chunk it is, the one pass finishes it either way.
TEST(CudaFlatten, OnePassTakesUnsortedChunksPastItsMean)
{
    FPC_REQUIRE_CUDA();
    const int width = 128, height = 64;
    const std::vector<uint32_t> counts = shallow_counts(417, 17);
    cuda::GpuSchedulePolicy large;
    large.small_one_pass_max_pixels = 0;
    for (bool unsorted : {false, true}) {
        const DeepImage deep = points_image(width, height, counts, 418, unsorted, 0.5f);
        const double mean = double(deep.sample_count()) / double(deep.pixel_count());
        ASSERT_GT(mean, large.one_pass_max_mean);
        ASSERT_LE(mean, large.unsorted_one_pass_max_mean);
        ASSERT_LE(mean, large.small_one_pass_max_mean);
        cuda::Flattener& f = cuda::thread_flattener();
        f.upload(deep, 0, height - 1);
        for (const cuda::GpuSchedulePolicy& policy : {large, cuda::GpuSchedulePolicy{}}) {
            const FlatImage flat = run_uploaded(f, deep, FlattenOptions{}, policy);
            EXPECT_TRUE(near_reference(flat, fpc_test::reference_of(deep), deep)) << policy;
            const cuda::GpuRunStats& st = f.stats();
            EXPECT_EQ(st.one_pass_pixels, unsorted || policy != large ? st.nonempty_pixels : 0)
                << policy << " " << st;
        }
    }
}

/// A shallow chunk that the one pass finishes but for three pixels past its length bound: PPC
/// composites those when sorted, a warp each in a chunk of the size that gets a warp per pixel
/// (128x128) and a thread each in a larger one (512x512), each within its bound; unsorted, the
/// warp sorts composite them, and PPC (a thread per pixel) passes over what they leave.
TEST(CudaFlatten, OnePassLeavesItsFewLongPixelsToPpc)
{
    FPC_REQUIRE_CUDA();
    for (int side : {128, 512}) {
        std::mt19937_64 rng(419);
        std::vector<uint32_t> counts(size_t(side * side));
        for (uint32_t& c : counts)
            c = uint32_t(rng() % 4);
        counts[7] = 34;
        counts[counts.size() / 2] = 40;
        counts[counts.size() - 3] = 44;
        for (bool unsorted : {false, true}) {
            SCOPED_TRACE(testing::Message() << side << "x" << side << ", unsorted " << unsorted);
            const DeepImage deep = points_image(side, side, counts, 420, unsorted, 0.5f);
            const cuda::GpuSchedulePolicy policy;
            const uint64_t samples = deep.sample_count();
            ASSERT_LE(44u, side == 128 ? policy.deep_pass_max_depth(samples)
                                       : policy.thread_pixel_max_depth(samples));
            cuda::Flattener& f = cuda::thread_flattener();
            f.upload(deep, 0, side - 1);
            const FlatImage flat = run_uploaded(f, deep, FlattenOptions{}, policy);
            EXPECT_TRUE(near_reference(flat, fpc_test::reference_of(deep), deep));
            const cuda::GpuRunStats& st = f.stats();
            EXPECT_EQ(st.one_pass_pixels, st.nonempty_pixels - 3) << st;
            EXPECT_EQ(st.sort_composited, unsorted ? 3 : 0) << st;
            EXPECT_EQ(st.schedule, Schedule::Pixel) << st;
            EXPECT_EQ(st.ppc_lanes, side == 128 && !unsorted ? 32u : 1u) << st;
        }
    }
}

namespace {

/// Whether the deep one pass (deep_pass_pvt.cuh) finishes pixel p of `deep` (ZBack as channel
/// 5): point samples at distinct depths, at most max_len of them in order or at most sort_max,
/// or more in order (listed for deep_long_kernel, which sorts none); *sorted_here says it had to
/// sort it.
bool deep_pass_finishes(const DeepImage& deep, int64_t p, uint32_t max_len, uint32_t sort_max,
                        bool* sorted_here)
{
    const uint32_t n = deep.samples_in_pixel(p);
    const float* z = deep.floats(4) + deep.offsets()[p];
    const float* zback = deep.floats(5) + deep.offsets()[p];
    std::vector<float> depths(z, z + n);
    bool points = true, in_order = true;
    for (uint32_t k = 0; k < n; ++k) {
        points = points && zback[k] <= z[k];
        in_order = in_order && (k == 0 || z[k - 1] < z[k]);
    }
    std::sort(depths.begin(), depths.end());
    const bool distinct = std::adjacent_find(depths.begin(), depths.end()) == depths.end();
    *sorted_here = !in_order;
    const bool by_warp = n <= max_len && (in_order || n <= sort_max);
    const bool listed = n > max_len && in_order;
    return n > 0 && points && distinct && (by_warp || listed);
}

} // namespace

/// A chunk that takes the deep one pass (a warp per pixel, 128 samples a step; ZBack channel):
/// pixels of 1, 127-129, 257 and 385 samples in order; out of order at a lane's edge (samples
/// 3/4), a warp's (31/32) and a step's (127/128, 255/256), and reversed (100 and
/// kDeepPassSortMax samples); out of order one sample past kDeepPassSortMax and further; two
/// samples at one depth inside a lane, at a lane's edge and at a step's; a volume; an opaque
/// first sample before a break far behind it; pixels past the pass's length bound, listed for
/// deep_long_kernel (parts of kDeepLongPart samples), which finishes the ones in order and
/// classifies the others: 1100 samples in order and out of order, 4096 in order (four whole
/// parts), 5000 out of order at a part's edge, 3000 inside the second part, two samples at one
/// depth at a part's edge, a volume in the last part, an opaque sample with an infinite colour
/// two parts behind it (0 * Inf must not reach the sum). The pixels it finishes are the ones
/// deep_pass_finishes predicts (the others go to the band sorts, FPC or the general path), and
/// the result equals the reference under Auto and Pixel, with the sort of pixels past one step
/// and without it (deep_sort_max_mean), and with every pixel past the bound (more than the list
/// holds: the pass classifies the rest); and under Fragment.
TEST(CudaFlatten, DeepOnePassFinishesWhatItCanAndLeavesTheRest)
{
    FPC_REQUIRE_CUDA();
    const int width = 128, height = 64;
    std::vector<uint32_t> counts(size_t(width * height), 64);
    constexpr uint32_t kSorts = cuda::kDeepPassSortMax;
    constexpr uint32_t kPart = cuda::kDeepLongPart;
    const uint32_t special[] = {1,   127,  128,  129,  257,  385,  64,   64,  300,    300,
                                100, 300,  64,   64,   64,   200,  1100, 0,   kSorts, kSorts + 1,
                                700, 1100, 5000, 3000, 2500, 4096, 2100, 3000};
    for (size_t k = 0; k < std::size(special); ++k)
        counts[100 + 37 * k] = special[k];
    DeepImage deep = points_image(width, height, counts, 501, false, 0.3f);
    const cuda::GpuSchedulePolicy policy;
    const uint32_t max_len = policy.deep_pass_max_depth(deep.sample_count());
    ASSERT_TRUE(policy.deep_pass(uint64_t(width * height),
                                 double(deep.sample_count()) / double(width * height)));
    ASSERT_GT(max_len, 700u);
    ASSERT_LT(kSorts + 1, 700u);
    ASSERT_LT(max_len, 1100u);
    auto z_of = [&](size_t k) { return deep.floats(4) + deep.offsets()[100 + 37 * k]; };
    std::swap(z_of(6)[3], z_of(6)[4]);     // 64: a lane's edge
    std::swap(z_of(7)[31], z_of(7)[32]);   // 64: a warp's
    std::swap(z_of(8)[127], z_of(8)[128]); // 300: a step's
    std::swap(z_of(9)[255], z_of(9)[256]); // 300: the second step's
    std::reverse(z_of(10), z_of(10) + 100);
    z_of(11)[128] = z_of(11)[127];                        // 300: a tie at a step's edge
    z_of(12)[2] = z_of(12)[1];                            // 64: inside a lane
    z_of(13)[4] = z_of(13)[3];                            // 64: at a lane's edge
    deep.floats(3)[deep.offsets()[100 + 37 * 15]] = 1.0f; // 200: opaque, then
    std::swap(z_of(15)[150], z_of(15)[151]);              // out of order behind it
    std::reverse(z_of(18), z_of(18) + kSorts);
    std::swap(z_of(19)[300], z_of(19)[301]);         // one past what the pass sorts
    std::swap(z_of(20)[5], z_of(20)[6]);             // 700
    std::swap(z_of(21)[600], z_of(21)[601]);         // 1100, past the bound
    std::swap(z_of(22)[kPart - 1], z_of(22)[kPart]); // 5000: the first part's edge
    z_of(23)[2 * kPart] = z_of(23)[2 * kPart - 1];   // 3000: a tie at the second's
    const uint64_t opaque = deep.offsets()[100 + 37 * 24] + 10;
    deep.floats(3)[opaque] = 1.0f;            // 2500: opaque, then
    deep.floats(0)[opaque + 2090] = INFINITY; // an infinite red two parts behind
    deep.floats(1)[opaque + 1] = INFINITY;    // and an infinite green in its FPC tile
    ASSERT_EQ(opaque / cuda::kTile, (opaque + 1) / cuda::kTile);
    std::swap(z_of(27)[1500], z_of(27)[1501]); // 3000: inside the second part
    deep = with_point_zback(deep);
    deep.floats(5)[deep.offsets()[100 + 37 * 14] + 40] += 0.0005f;   // 64: a volume
    deep.floats(5)[deep.offsets()[100 + 37 * 26] + 2090] += 0.0005f; // 2100: in its last part
    // What the pass finishes and sorts, sorting pixels of up to sort_max.
    auto predict = [&](uint32_t sort_max, int64_t& finished, int64_t& sorted_here) {
        finished = sorted_here = 0;
        for (int64_t p = 0; p < deep.pixel_count(); ++p) {
            bool sorted = false;
            if (deep_pass_finishes(deep, p, max_len, sort_max, &sorted)) {
                ++finished;
                sorted_here += sorted;
            }
        }
    };
    cuda::GpuSchedulePolicy one_step = policy;
    one_step.deep_sort_max_mean = 0.0;
    int64_t finished = 0, sorted_here = 0, one_step_finished = 0, one_step_sorted = 0;
    predict(kSorts, finished, sorted_here);
    predict(cuda::kDeepPassStepSortMax, one_step_finished, one_step_sorted);
    // The lane's, the warp's and both steps' edges, the reversed ones, the break behind opacity;
    // in one step, the lane's and the warp's edge and the reversed 100.
    ASSERT_EQ(sorted_here, 7);
    ASSERT_EQ(one_step_sorted, 3);
    const FlatImage ref = fpc_test::reference_of(deep);
    cuda::Flattener& f = cuda::thread_flattener();
    f.upload(deep, 0, height - 1);
    for (const cuda::GpuSchedulePolicy& pol : {policy, one_step}) {
        const bool long_sorts = pol == policy;
        for (Schedule schedule : {Schedule::Pixel, Schedule::Auto}) {
            const FlatImage flat = run_uploaded(f, deep, schedule, pol);
            EXPECT_TRUE(near_reference(flat, ref, deep)) << to_string(schedule) << ", " << pol;
            const cuda::GpuRunStats& st = f.stats();
            EXPECT_EQ(st.one_pass_pixels, long_sorts ? finished : one_step_finished) << st;
            EXPECT_EQ(st.one_pass_sorted, long_sorts ? sorted_here : one_step_sorted) << st;
            EXPECT_EQ(st.long_walked, 8) << st;    // every pixel past the bound: in order in front
            EXPECT_EQ(st.general_pixels, 6) << st; // the four ties and the two volumes
        }
    }
    cuda::GpuSchedulePolicy all_listed = policy;
    all_listed.warp_pixel_max_depth_share = 0.0;
    ASSERT_EQ(all_listed.deep_pass_max_depth(deep.sample_count()), 0u);
    for (Schedule schedule : {Schedule::Pixel, Schedule::Auto}) {
        const FlatImage flat = run_uploaded(f, deep, schedule, all_listed);
        EXPECT_TRUE(near_reference(flat, ref, deep))
            << to_string(schedule) << ", every pixel listed";
        const cuda::GpuRunStats& st = f.stats();
        EXPECT_GT(st.one_pass_pixels, 0) << st;
        EXPECT_LE(st.one_pass_pixels, int64_t(cuda::kDeepLongMax)) << st;
    }
    // FPC's scan over the opaque sample and the infinite colours too.
    EXPECT_TRUE(near_reference(run_uploaded(f, deep, Schedule::Fragment, policy), ref, deep))
        << "fragment";
}

/// An unsorted chunk that takes the deep one pass (which sorts its pixels of 64 samples), with
/// pixels past the pass's length bound: 3000 and 5000 samples shuffled, 2500 in order (listed
/// for deep_long_kernel, which finishes it), 2100 shuffled with two samples at one depth, 4000
/// shuffled with an opaque front sample and an infinite red at the back, 2600 shuffled with a
/// volume over the samples behind its front one, stored past its first step. The pass lists the
/// shuffled ones unwalked (out of order in their first step) and leaves them to the band sorts,
/// then deep_long_sorted_kernel composites them, so that Auto stays pixel-parallel (FPC would
/// read the whole chunk for them); the tied one and the volume (found after the sort) go to the
/// general path. The result equals the reference under Auto and Pixel.
TEST(CudaFlatten, DeepLongPixelsCompositedAfterTheBandSorts)
{
    FPC_REQUIRE_CUDA();
    const int width = 128, height = 64;
    std::vector<uint32_t> counts(size_t(width * height), 64);
    const uint32_t special[] = {3000, 5000, 2500, 2100, 4000, 2600};
    for (size_t k = 0; k < std::size(special); ++k)
        counts[200 + 53 * k] = special[k];
    DeepImage deep = points_image(width, height, counts, 907, true, 0.3f);
    auto at = [&](size_t k) { return deep.offsets()[200 + 53 * k]; };
    auto z_of = [&](size_t k) { return deep.floats(4) + at(k); };
    std::sort(z_of(2), z_of(2) + special[2]);
    z_of(3)[10] = z_of(3)[20];
    const float* z4 = z_of(4);
    deep.floats(3)[at(4) + uint64_t(std::min_element(z4, z4 + special[4]) - z4)] = 1.0f;
    deep.floats(0)[at(4) + uint64_t(std::max_element(z4, z4 + special[4]) - z4)] = INFINITY;
    const uint64_t step = cuda::kDeepPassStepSortMax; // the deep pass's step
    const float* z5 = z_of(5) + step;
    const uint64_t volume =
        at(5) + step + uint64_t(std::min_element(z5, z5 + special[5] - step) - z5);
    deep = with_point_zback(deep);
    deep.floats(5)[volume] += 0.02f; // over about 20 samples behind it
    const cuda::GpuSchedulePolicy policy;
    const uint32_t max_len = policy.deep_pass_max_depth(deep.sample_count());
    ASSERT_TRUE(policy.deep_pass(uint64_t(width * height),
                                 double(deep.sample_count()) / double(width * height)));
    ASSERT_GT(max_len, 64u);
    ASSERT_LT(max_len, 2100u);
    int64_t finished = 0;
    for (int64_t p = 0; p < deep.pixel_count(); ++p) {
        bool sorted = false;
        finished += deep_pass_finishes(deep, p, max_len, cuda::kDeepPassSortMax, &sorted);
    }
    ASSERT_EQ(finished, width * height - 5); // all but the five shuffled long ones
    const FlatImage ref = fpc_test::reference_of(deep);
    cuda::Flattener& f = cuda::thread_flattener();
    f.upload(deep, 0, height - 1);
    for (Schedule schedule : {Schedule::Pixel, Schedule::Auto}) {
        const FlatImage flat = run_uploaded(f, deep, schedule, policy);
        EXPECT_TRUE(near_reference(flat, ref, deep)) << to_string(schedule);
        const cuda::GpuRunStats& st = f.stats();
        EXPECT_EQ(st.one_pass_pixels, finished) << st;
        EXPECT_EQ(st.long_walked, 1) << st; // the one in order
        EXPECT_EQ(st.schedule, Schedule::Pixel) << st;
        EXPECT_EQ(st.general_pixels, 2) << st; // the tie and the volume
    }
}

/// A chunk of few, very deep pixels takes the deep one pass with a block per pixel
/// (deep_block_pvt.cuh), whose warps walk a part of a pixel each (kDeepBlockWarps, 8): pixels of
/// 1, 5, 9 and 0 samples (parts empty); out of order at a part's edge and inside a part, and
/// reversed; two samples at one depth at a part's edge; a volume; an opaque sample with an
/// infinite colour far behind it, in another part (0 * Inf must not reach the sum); two pixels
/// past the pass's length bound, listed for deep_long_kernel, one in order, one out of order at
/// the edge of its parts (kDeepLongPart). The pixels it finishes are the ones
/// deep_pass_finishes predicts with no sorting, and the result equals the reference under Auto
/// and Pixel, on 256 pixels and on 1,000 (more than the device's blocks at once).
TEST(CudaFlatten, DeepBlockPassFinishesFewDeepPixels)
{
    FPC_REQUIRE_CUDA();
    struct Case {
        int width, height;
        uint32_t long_len; // past the bound
    };
    // 256 pixels, a block each at once; 1,000, more than the device holds at once (an H100 holds
    // 528 blocks of the kernel at 3 colours), so that its blocks take several pixels each.
    for (const Case& c : {Case{16, 16, 14000}, Case{40, 25, 60000}}) {
        const int width = c.width, height = c.height;
        std::vector<uint32_t> counts(size_t(width * height));
        for (size_t p = 0; p < counts.size(); ++p)
            counts[p] = (width * height > 256 ? 1100 : 1500) + uint32_t(p * 7919 % 300);
        const uint32_t special[] = {0, 1600, 1600,       1600, 1600, 1600,
                                    1, 9,    c.long_len, 1600, 5,    c.long_len};
        for (size_t k = 0; k < std::size(special); ++k)
            counts[3 + 11 * k] = special[k];
        DeepImage deep = points_image(width, height, counts, 733, false, 0.3f);
        const cuda::GpuSchedulePolicy policy;
        const double mean = double(deep.sample_count()) / double(width * height);
        ASSERT_FALSE(policy.deep_pass(uint64_t(width * height), mean));
        ASSERT_TRUE(policy.deep_block(uint64_t(width * height), mean));
        const uint32_t max_len = policy.deep_block_max_depth(deep.sample_count());
        ASSERT_GT(max_len, 1800u);
        ASSERT_LT(max_len, c.long_len);
        auto at = [&](size_t k) { return deep.offsets()[3 + 11 * k]; };
        auto z_of = [&](size_t k) { return deep.floats(4) + at(k); };
        std::swap(z_of(1)[199], z_of(1)[200]);   // 1600 in parts of 200: the first part's edge
        std::swap(z_of(2)[500], z_of(2)[501]);   // inside the third part
        z_of(3)[400] = z_of(3)[399];             // a tie at the third part's edge
        deep.floats(3)[at(5) + 10] = 1.0f;       // opaque, then
        deep.floats(0)[at(5) + 1200] = INFINITY; // an infinite red in the seventh part
        std::reverse(z_of(9), z_of(9) + special[9]);
        std::swap(z_of(11)[cuda::kDeepLongPart - 1], z_of(11)[cuda::kDeepLongPart]);
        deep = with_point_zback(deep);
        deep.floats(5)[at(4) + 1000] += 0.0005f; // a volume
        int64_t finished = 0;
        for (int64_t p = 0; p < deep.pixel_count(); ++p) {
            bool sorted = false;
            finished += deep_pass_finishes(deep, p, max_len, 0, &sorted);
        }
        ASSERT_EQ(finished, width * height - 7); // all but the empty pixel and six specials
        const FlatImage ref = fpc_test::reference_of(deep);
        cuda::Flattener& f = cuda::thread_flattener();
        f.upload(deep, 0, height - 1);
        for (Schedule schedule : {Schedule::Pixel, Schedule::Auto}) {
            const FlatImage flat = run_uploaded(f, deep, schedule, policy);
            EXPECT_TRUE(near_reference(flat, ref, deep))
                << width << "x" << height << ", " << to_string(schedule);
            const cuda::GpuRunStats& st = f.stats();
            EXPECT_EQ(st.one_pass_pixels, finished) << st;
            EXPECT_EQ(st.one_pass_sorted, 0) << st;
            EXPECT_GE(st.general_pixels, 2) << st; // the tie and the volume
        }
    }
}

TEST(CudaFlattenLarge, PixelsOf1To100000SamplesUnsorted)
{
    FPC_REQUIRE_CUDA();
    check_wide_depth_range(true);
}
TEST(CudaFlattenLarge, PixelsOf1To100000SamplesSorted)
{
    FPC_REQUIRE_CUDA();
    check_wide_depth_range(false);
}

/// A 100,000-sample pixel with volumes, coincident samples and stored order shuffled: the
/// general path and the large-pixel sort (device-wide, by the 64-bit (Z, ZBack) key alone) on
/// one very deep pixel.
TEST(CudaFlattenLarge, GeneralPixelWith100000Samples)
{
    FPC_REQUIRE_CUDA();
    RandomDeepOptions o;
    o.seed = 501;
    o.width = 16;
    o.height = 8;
    o.big_pixel_samples = 100000;
    o.mean_samples = 500;
    o.max_samples = 5000;
    o.volume_fraction = 0.1;
    o.unsorted_fraction = 1.0;
    o.opaque_fraction = 0.0;
    DeepImage deep = fpc_test::random_deep(o);
    scale_alphas(deep, 0.01f);
    const FlatImage ref = fpc_test::reference_of(deep);
    for (Schedule schedule : {Schedule::Pixel, Schedule::Fragment, Schedule::Auto})
        EXPECT_TRUE(near_reference(cuda_flatten(deep, schedule), ref, deep)) << to_string(schedule);
}
