// The filtered z mode on the GPU: hand-computed cases (working in comments) through every
// schedule, where the coverage alpha is composited, under another policy, with 1/Z and a fill,
// invisible while another group is visible, and in a second pass of its group; then every random
// suite in bands against the reference and the CPU. Skips cleanly without a CUDA device.
#include "random_suites.h"
#include "require_cuda.h"
#include "test_support.h"

#include <fpc/flatten.h>
#include <fpc/flatten_reference.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

using namespace fpc;
using fpc_test::make_deep;

namespace {

const float k_inf = std::numeric_limits<float>::infinity();
constexpr double k_tol = 1e-6;
/// Backends and schedules agree to float rounding of the outputs.
constexpr fpc_test::Tolerance k_tolerance{1e-5, 1e-5};

/// R, A, Z, ZBack; pixel by pixel:
///   0: points at 2 (A 0.5) and 4 (A 0.5), sorted: Z * A = 1 and 2, composite 1 + 0.5 * 2 = 2,
///      A = 0.75, Z = 2 / 0.75 = 8/3
///   1: the same points stored in reverse order (sorted on the GPU): Z = 8/3
///   2: one point of alpha 0 (with colour): an empty pixel, Z = the fill
///   3: a volume [0, 4) of alpha 0.75 and a point at 2 of alpha 0.5. Tidy: [0, 2) alpha
///      1 - 0.25^0.5 = 0.5 (midpoint 1), the point (2), [2, 4) alpha 0.5 (midpoint 3);
///      composite 1 * 0.5 * 1 + 0.5 * 0.5 * 2 + 0.25 * 0.5 * 3 = 1.375, A = 0.875, Z = 11/7
///   4: empty
DeepImage filtered_cases()
{
    const std::vector<ChannelSpec> specs = {{"R", PixelType::Float},
                                            {"A", PixelType::Float},
                                            {"Z", PixelType::Float},
                                            {"ZBack", PixelType::Float}};
    return make_deep(specs, {{{0.25, 0.5, 2, 2}, {0.5, 0.5, 4, 4}},
                             {{0.5, 0.5, 4, 4}, {0.25, 0.5, 2, 2}},
                             {{0.3, 0.0, 1, 1}},
                             {{0.375, 0.75, 0, 4}, {0.25, 0.5, 2, 2}},
                             {}});
}

double at(const FlatImage& flat, const char* channel, int x)
{
    const int c = flat.find_channel(channel);
    EXPECT_GE(c, 0) << channel;
    return c < 0 ? std::nan("") : double(flat.floats(c)[flat.pixel_index(x, 0)]);
}

/// The CUDA flatten of `deep` under each schedule, after checking it against the reference.
std::vector<FlatImage> cuda_flattens(const DeepImage& deep, FlattenOptions options)
{
    const FlatImage ref = fpc_test::reference_of(deep, options);
    std::vector<FlatImage> out;
    for (Schedule schedule : {Schedule::Pixel, Schedule::Fragment, Schedule::Auto}) {
        options.schedule = schedule;
        FlatImage flat = make_flat_image(deep, options);
        flatten(flat, deep, options, Exec{Backend::Cuda, 1});
        EXPECT_TRUE(fpc_test::flat_near(flat, ref, k_tolerance)) << to_string(schedule);
        out.push_back(std::move(flat));
    }
    return out;
}

FlattenOptions filtered()
{
    FlattenOptions o;
    o.z_mode = ZMode::Filtered;
    return o;
}

} // namespace

TEST(CudaFilteredZ, CompositesTheTidyMidpoints)
{
    FPC_REQUIRE_CUDA();
    for (const FlatImage& flat : cuda_flattens(filtered_cases(), filtered())) {
        EXPECT_NEAR(at(flat, "A", 0), 0.75, k_tol);
        EXPECT_NEAR(at(flat, "Z", 0), 8.0 / 3.0, k_tol);
        EXPECT_NEAR(at(flat, "Z", 1), 8.0 / 3.0, k_tol);
        EXPECT_EQ(at(flat, "Z", 2), k_inf);
        EXPECT_EQ(at(flat, "A", 2), 0.0);
        EXPECT_NEAR(at(flat, "A", 3), 0.875, k_tol);
        EXPECT_NEAR(at(flat, "Z", 3), 11.0 / 7.0, k_tol);
        EXPECT_EQ(at(flat, "Z", 4), k_inf);
        EXPECT_EQ(flat.find_channel("ZBack"), -1);
    }
}

TEST(CudaFilteredZ, CoverageAlphaUnderAnotherPolicyStillDividesZ)
{
    FPC_REQUIRE_CUDA();
    // A takes the greatest alpha; Z still divides by the composited coverage alpha.
    FlattenOptions o = filtered();
    o.channel_rules = parse_policy_rules("A=max");
    for (const FlatImage& flat : cuda_flattens(filtered_cases(), o)) {
        EXPECT_NEAR(at(flat, "A", 0), 0.5, k_tol);
        EXPECT_NEAR(at(flat, "Z", 0), 8.0 / 3.0, k_tol);
        EXPECT_NEAR(at(flat, "A", 3), 0.75, k_tol);
        EXPECT_NEAR(at(flat, "Z", 3), 11.0 / 7.0, k_tol);
        EXPECT_EQ(at(flat, "Z", 2), k_inf);
    }
}

TEST(CudaFilteredZ, InverseDepthAndFill)
{
    FPC_REQUIRE_CUDA();
    FlattenOptions o = filtered();
    o.inverse_depth = true;
    o.empty_depth = 0.5f;
    for (const FlatImage& flat : cuda_flattens(filtered_cases(), o)) {
        EXPECT_NEAR(at(flat, "Z", 0), 3.0 / 8.0, k_tol);
        EXPECT_NEAR(at(flat, "Z", 3), 7.0 / 11.0, k_tol);
        EXPECT_EQ(at(flat, "Z", 2), 2.0); // 1 / 0.5
        EXPECT_EQ(at(flat, "Z", 4), 2.0);
    }
}

TEST(CudaFilteredZ, ZeroCoverageAlphaInAVisiblePixelGetsTheFill)
{
    FPC_REQUIRE_CUDA();
    // R goes with AR, which is 0.5; the coverage alpha A is 0: the pixel is visible (R = 0.25,
    // AR = 0.5) but its filtered depth is undefined, so Z is the fill.
    const std::vector<ChannelSpec> specs = {{"R", PixelType::Float},
                                            {"AR", PixelType::Float},
                                            {"A", PixelType::Float},
                                            {"Z", PixelType::Float}};
    const DeepImage deep = make_deep(specs, {{{0.25, 0.5, 0.0, 3}}});
    for (const FlatImage& flat : cuda_flattens(deep, filtered())) {
        EXPECT_NEAR(at(flat, "R", 0), 0.25, k_tol);
        EXPECT_NEAR(at(flat, "AR", 0), 0.5, k_tol);
        EXPECT_EQ(at(flat, "Z", 0), k_inf);
    }
}

TEST(CudaFilteredZ, DepthInTheSecondPassOfItsGroup)
{
    FPC_REQUIRE_CUDA();
    // Five colours of A and the premultiplied depth: six, so the depth rides a second pass.
    // Alphas and depths as in filtered_cases() pixels 0 and 3.
    const std::vector<ChannelSpec> specs = {{"R", PixelType::Float}, {"G", PixelType::Float},
                                            {"B", PixelType::Float}, {"X", PixelType::Float},
                                            {"Y", PixelType::Float}, {"A", PixelType::Float},
                                            {"Z", PixelType::Float}, {"ZBack", PixelType::Float}};
    const DeepImage deep = make_deep(
        specs, {{{0.1, 0.2, 0.3, 0.4, 0.5, 0.5, 2, 2}, {0.5, 0.4, 0.3, 0.2, 0.1, 0.5, 4, 4}},
                {{0.1, 0.2, 0.3, 0.4, 0.5, 0.75, 0, 4}, {0.1, 0.1, 0.1, 0.1, 0.1, 0.5, 2, 2}}});
    for (const FlatImage& flat : cuda_flattens(deep, filtered())) {
        EXPECT_NEAR(at(flat, "Z", 0), 8.0 / 3.0, k_tol);
        EXPECT_NEAR(at(flat, "Z", 1), 11.0 / 7.0, k_tol);
        // Y of pixel 0: 0.5 + (1 - 0.5) * 0.1
        EXPECT_NEAR(at(flat, "Y", 0), 0.55, k_tol);
    }
}

namespace {
class CudaFilteredZSuite : public ::testing::TestWithParam<fpc_test::RandomSuite> {};
} // namespace

// Bands of 1, 3 and 7 rows through each schedule: the CUDA filtered depth equals the reference
// and the CPU's.
TEST_P(CudaFilteredZSuite, BandsEqualReferenceAndCpu)
{
    FPC_REQUIRE_CUDA();
    const DeepImage deep = fpc_test::random_deep(GetParam().options);
    FlattenOptions options = filtered();
    const FlatImage ref = fpc_test::reference_of(deep, options);
    FlatImage cpu = make_flat_image(deep, options);
    flatten(cpu, deep, options, Exec{Backend::Cpu, 2});
    const Box2i& w = deep.data_window();
    for (Schedule schedule : {Schedule::Pixel, Schedule::Fragment}) {
        options.schedule = schedule;
        for (int rows : {1, 3, 7}) {
            FlatImage gpu = make_flat_image(deep, options);
            for (int y = w.ymin; y <= w.ymax; y += rows) {
                const DeepImage band = fpc_test::band_of(deep, y, std::min(w.ymax, y + rows - 1));
                flatten(gpu, band, options, Exec{Backend::Cuda, 1});
            }
            EXPECT_TRUE(fpc_test::flat_near(gpu, ref, k_tolerance))
                << to_string(schedule) << ", bands of " << rows << " rows";
            EXPECT_TRUE(fpc_test::flat_near(gpu, cpu, k_tolerance))
                << to_string(schedule) << ", bands of " << rows << " rows, against the CPU";
        }
    }
}

INSTANTIATE_TEST_SUITE_P(Random, CudaFilteredZSuite, ::testing::ValuesIn(fpc_test::random_suites()),
                         [](const ::testing::TestParamInfo<fpc_test::RandomSuite>& param) {
                             return std::string(param.param.name);
                         });
