// Flatten options of SPEC.md sections 4 and 5: z modes, empty-pixel fill, 1/Z, channel policies.
// Hand-computed cases run on the reference and on both CPU schedules (working in comments);
// random suites compare the fast path with the reference for every option.
#include "random_suites.h"
#include "test_support.h"

#include <fpc/error.h>
#include <fpc/flatten.h>
#include <fpc/flatten_reference.h>

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

using namespace fpc;
using fpc_test::make_deep;

namespace {

constexpr double k_tol = 1e-6;
const float k_inf = std::numeric_limits<float>::infinity();

/// The flatten of `deep` by the reference and by each CPU schedule, with their names.
std::vector<std::pair<std::string, FlatImage>> all_flattens(const DeepImage& deep,
                                                            FlattenOptions options)
{
    std::vector<std::pair<std::string, FlatImage>> out;
    out.emplace_back("reference", fpc_test::reference_of(deep, options));
    for (Schedule schedule : {Schedule::Pixel, Schedule::Fragment}) {
        options.schedule = schedule;
        FlatImage flat = make_flat_image(deep, options);
        flatten(flat, deep, options, Exec{Backend::Cpu, 2});
        out.emplace_back(to_string(schedule), std::move(flat));
    }
    return out;
}

/// Value of `channel` at pixel x of row 0 (UINT as double).
double at(const FlatImage& flat, const char* channel, int x)
{
    const int c = flat.find_channel(channel);
    EXPECT_GE(c, 0) << channel;
    if (c < 0)
        return std::nan("");
    const int64_t p = flat.pixel_index(x, 0);
    if (flat.channels()[c].type == PixelType::Uint)
        return double(flat.uints(c)[p]);
    return double(flat.floats(c)[p]);
}

const std::vector<ChannelSpec> k_specs = {{"R", PixelType::Float},
                                          {"A", PixelType::Float},
                                          {"Z", PixelType::Float},
                                          {"ZBack", PixelType::Float},
                                          {"id", PixelType::Uint}};

/// Pixel 0, stored out of order:  R     A    Z  ZBack id
///   s0 a volume [4, 6)           0.25  0.5  4  6     7
///   s1 an invisible point        0.1   0    2  2     3
///   s2 a point                   0.5   0.5  3  3     5
/// Sorted: s1 (2), s2 (3), s0 (4..6); visible: s2, s0; nothing overlaps, so tidy = sorted.
/// Pixel 1 is empty.
DeepImage three_samples()
{
    return make_deep(k_specs,
                     {{{0.25, 0.5, 4, 6, 7}, {0.1, 0.0, 2, 2, 3}, {0.5, 0.5, 3, 3, 5}}, {}});
}

} // namespace

TEST(FlattenModes, FrontIsTheDefault)
{
    for (const auto& [name, flat] : all_flattens(three_samples(), {})) {
        EXPECT_EQ(flat.find_channel("ZBack"), -1) << name;
        EXPECT_NEAR(at(flat, "Z", 0), 3.0, k_tol) << name; // s2, the first visible
        EXPECT_EQ(at(flat, "id", 0), 5.0) << name;
        // R = 0.1 (s1 emits, alpha 0) + 1 * 0.5 + (1 - 0.5) * 0.25 = 0.725
        EXPECT_NEAR(at(flat, "R", 0), 0.725, k_tol) << name;
        EXPECT_NEAR(at(flat, "A", 0), 0.75, k_tol) << name;
        EXPECT_EQ(at(flat, "Z", 1), k_inf) << name;
    }
}

TEST(FlattenModes, FilteredCompositesMidpoints)
{
    FlattenOptions o;
    o.z_mode = ZMode::Filtered;
    for (const auto& [name, flat] : all_flattens(three_samples(), o)) {
        // Premultiplied midpoints: s1 2 * 0 = 0, s2 3 * 0.5 = 1.5, s0 5 * 0.5 = 2.5.
        // Composite: 0 + 1.5 + (1 - 0.5) * 2.5 = 2.75; divided by A = 0.75: 11/3.
        EXPECT_NEAR(at(flat, "Z", 0), 11.0 / 3.0, 1e-6) << name;
        EXPECT_NEAR(at(flat, "A", 0), 0.75, k_tol) << name;
        EXPECT_EQ(at(flat, "Z", 1), k_inf) << name;
    }
}

TEST(FlattenModes, FilteredUsesTheTidyMidpoints)
{
    // A volume [0, 4) of alpha 0.75 and a point at 2 of alpha 0.5. Tidy: [0, 2) alpha
    // 1 - 0.25^0.5 = 0.5 (midpoint 1), the point (2), [2, 4) alpha 0.5 (midpoint 3).
    // Composite of midpoint * alpha: 1 * 0.5 * 1 + 0.5 * 0.5 * 2 + 0.25 * 0.5 * 3 = 1.375;
    // alpha 1 - 0.5 * 0.5 * 0.5 = 0.875. Z = 1.375 / 0.875 = 11 / 7.
    const std::vector<ChannelSpec> specs = {
        {"A", PixelType::Float}, {"Z", PixelType::Float}, {"ZBack", PixelType::Float}};
    const DeepImage deep = make_deep(specs, {{{0.75, 0, 4}, {0.5, 2, 2}}});
    FlattenOptions o;
    o.z_mode = ZMode::Filtered;
    for (const auto& [name, flat] : all_flattens(deep, o)) {
        EXPECT_NEAR(at(flat, "A", 0), 0.875, k_tol) << name;
        EXPECT_NEAR(at(flat, "Z", 0), 11.0 / 7.0, 1e-6) << name;
    }
}

TEST(FlattenModes, RangeWritesLeastZAndGreatestZBack)
{
    FlattenOptions o;
    o.z_mode = ZMode::Range;
    for (const auto& [name, flat] : all_flattens(three_samples(), o)) {
        EXPECT_NEAR(at(flat, "Z", 0), 3.0, k_tol) << name; // s1 at 2 is invisible
        EXPECT_NEAR(at(flat, "ZBack", 0), 6.0, k_tol) << name;
        EXPECT_EQ(at(flat, "Z", 1), k_inf) << name;
        EXPECT_EQ(at(flat, "ZBack", 1), k_inf) << name;
    }
}

TEST(FlattenModes, RangeAddsZBackWhenTheInputHasNone)
{
    const std::vector<ChannelSpec> specs = {{"A", PixelType::Float}, {"Z", PixelType::Half}};
    const DeepImage deep = make_deep(specs, {{{0.5, 7}, {0.5, 2}, {0.0, 9}}});
    FlattenOptions o;
    o.z_mode = ZMode::Range;
    const std::vector<Channel> out = flatten_channels(deep.channels(), o);
    ASSERT_EQ(out.size(), 3u);
    EXPECT_EQ(out[2].name, "ZBack");
    EXPECT_EQ(out[2].role, ChannelRole::ZBack);
    for (const auto& [name, flat] : all_flattens(deep, o)) {
        EXPECT_NEAR(at(flat, "Z", 0), 2.0, k_tol) << name;
        EXPECT_NEAR(at(flat, "ZBack", 0), 7.0, k_tol) << name; // 9 has alpha 0
    }
}

TEST(FlattenModes, OpaqueIsWhereCoverageFirstReachesOne)
{
    // Pixel 0: a volume [3, 5) of alpha 0.5, an opaque volume [4, 8) and an opaque point at 6.
    // Tidy: [3, 4) alpha 1 - 0.5^0.5, then [4, 5) merged with an opaque part: alpha exactly 1.
    // Accumulated alpha reaches 1 at Z = 4. Pixel 1: nothing opaque: the fill (+inf).
    // Pixel 2: two samples of alpha 0.99999994 (the largest float below 1): never exactly 1.
    const std::vector<ChannelSpec> specs = {
        {"A", PixelType::Float}, {"Z", PixelType::Float}, {"ZBack", PixelType::Float}};
    const double below_one = std::nextafter(1.0f, 0.0f);
    const DeepImage deep = make_deep(specs, {{{0.5, 3, 5}, {1.0, 4, 8}, {1.0, 6, 6}},
                                             {{0.5, 1, 1}, {0.9, 2, 2}},
                                             {{below_one, 1, 1}, {below_one, 2, 2}}});
    FlattenOptions o;
    o.z_mode = ZMode::Opaque;
    for (const auto& [name, flat] : all_flattens(deep, o)) {
        EXPECT_NEAR(at(flat, "Z", 0), 4.0, k_tol) << name;
        EXPECT_EQ(at(flat, "Z", 1), k_inf) << name;
        EXPECT_EQ(at(flat, "Z", 2), k_inf) << name;
    }
}

TEST(FlattenModes, OpaqueUsesTheCoverageAlpha)
{
    // AR is opaque at 1, A only at 2: the coverage alpha is the base-layer A, so Z = 2.
    const std::vector<ChannelSpec> specs = {{"R", PixelType::Float},
                                            {"A", PixelType::Float},
                                            {"AR", PixelType::Float},
                                            {"Z", PixelType::Float}};
    const DeepImage deep = make_deep(specs, {{{0.5, 0.5, 1.0, 1}, {0.5, 1.0, 1.0, 2}}});
    FlattenOptions o;
    o.z_mode = ZMode::Opaque;
    for (const auto& [name, flat] : all_flattens(deep, o))
        EXPECT_NEAR(at(flat, "Z", 0), 2.0, k_tol) << name;
}

TEST(FlattenModes, EmptyDepthFillAndInverseDepth)
{
    FlattenOptions o;
    o.empty_depth = -1.0f;
    for (const auto& [name, flat] : all_flattens(three_samples(), o)) {
        EXPECT_NEAR(at(flat, "Z", 0), 3.0, k_tol) << name;
        EXPECT_EQ(at(flat, "Z", 1), -1.0) << name;
    }
    // Nuke: 1/Z, so the default fill +inf becomes 0 and Z = 3 becomes 1/3.
    o = {};
    o.inverse_depth = true;
    for (const auto& [name, flat] : all_flattens(three_samples(), o)) {
        EXPECT_NEAR(at(flat, "Z", 0), 1.0 / 3.0, k_tol) << name;
        EXPECT_EQ(at(flat, "Z", 1), 0.0) << name;
    }
    o.z_mode = ZMode::Range;
    for (const auto& [name, flat] : all_flattens(three_samples(), o)) {
        EXPECT_NEAR(at(flat, "Z", 0), 1.0 / 3.0, k_tol) << name;
        EXPECT_NEAR(at(flat, "ZBack", 0), 1.0 / 6.0, k_tol) << name;
        EXPECT_EQ(at(flat, "ZBack", 1), 0.0) << name;
    }
}

TEST(FlattenPolicies, FrontMinMaxOverVisibleSamples)
{
    FlattenOptions o;
    o.channel_rules = parse_policy_rules("R=min,id=max,A=front,Z=max");
    for (const auto& [name, flat] : all_flattens(three_samples(), o)) {
        EXPECT_NEAR(at(flat, "R", 0), 0.25, k_tol) << name; // min(0.5, 0.25); s1 is invisible
        EXPECT_EQ(at(flat, "id", 0), 7.0) << name;          // max(5, 7)
        EXPECT_NEAR(at(flat, "A", 0), 0.5, k_tol) << name;  // s2's own alpha
        EXPECT_NEAR(at(flat, "Z", 0), 4.0, k_tol) << name;  // max(3, 4)
        // Empty pixel: colour, alpha and ids 0, depths the fill.
        EXPECT_EQ(at(flat, "R", 1), 0.0) << name;
        EXPECT_EQ(at(flat, "id", 1), 0.0) << name;
        EXPECT_EQ(at(flat, "Z", 1), k_inf) << name;
    }
    o.channel_rules = parse_policy_rules("R=max,id=min,ZBack=max");
    for (const auto& [name, flat] : all_flattens(three_samples(), o)) {
        EXPECT_NEAR(at(flat, "R", 0), 0.5, k_tol) << name;
        EXPECT_EQ(at(flat, "id", 0), 5.0) << name;
        EXPECT_NEAR(at(flat, "ZBack", 0), 6.0, k_tol) << name; // written: it has a rule
        EXPECT_NEAR(at(flat, "Z", 0), 3.0, k_tol) << name;     // front
        // The alpha still composites: 0.5 + 0.5 * 0.5.
        EXPECT_NEAR(at(flat, "A", 0), 0.75, k_tol) << name;
    }
}

TEST(FlattenPolicies, IdsAreNeverBlended)
{
    FlattenOptions o;
    o.channel_rules = parse_policy_rules("*=composite");
    FlatImage flat;
    try {
        flat = make_flat_image(three_samples(), o);
        FAIL() << "expected an error";
    } catch (const Error& e) {
        EXPECT_EQ(e.code(), ErrorCode::InvalidArgument);
        EXPECT_NE(std::string(e.what()).find("\"Z\""), std::string::npos) << e.what();
    }
    o.channel_rules = parse_policy_rules("id=composite");
    EXPECT_THROW(make_flat_image(three_samples(), o), Error);
    flat = make_flat_image(three_samples());
    EXPECT_THROW(flatten(flat, three_samples(), o, Exec{Backend::Cpu, 1}), Error);
}

TEST(FlattenModes, FilteredModeRunsOnEveryBackend)
{
    // The CUDA backend has the filtered mode too (tests/gpu/flatten_modes_cuda_test.cpp): the
    // mode no longer moves a flatten to the CPU.
    FlattenOptions o;
    o.z_mode = ZMode::Filtered;
    EXPECT_EQ(flatten_backend(o, Backend::Auto), resolve_backend(Backend::Auto));
    EXPECT_EQ(flatten_backend(o, Backend::Cpu), Backend::Cpu);
}

namespace {

using SuiteAndOptions = std::tuple<fpc_test::RandomSuite, fpc_test::OptionCase>;
class FlattenOptionSuite : public ::testing::TestWithParam<SuiteAndOptions> {};

/// Fast path vs reference, to float rounding of the output.
constexpr fpc_test::Tolerance k_tolerance{1e-5, 1e-5};

} // namespace

TEST_P(FlattenOptionSuite, SchedulesEqualReference)
{
    const DeepImage deep = fpc_test::random_deep(std::get<0>(GetParam()).options);
    FlattenOptions options = std::get<1>(GetParam()).options;
    const FlatImage ref = fpc_test::reference_of(deep, options);
    for (Schedule schedule : {Schedule::Pixel, Schedule::Fragment}) {
        options.schedule = schedule;
        FlatImage flat = make_flat_image(deep, options);
        flatten(flat, deep, options, Exec{Backend::Cpu, 2});
        EXPECT_TRUE(fpc_test::flat_near(flat, ref, k_tolerance)) << to_string(schedule);
    }
}

INSTANTIATE_TEST_SUITE_P(Random, FlattenOptionSuite,
                         ::testing::Combine(::testing::ValuesIn(fpc_test::random_suites()),
                                            ::testing::ValuesIn(fpc_test::flatten_option_cases())),
                         [](const ::testing::TestParamInfo<SuiteAndOptions>& param) {
                             return std::string(std::get<0>(param.param).name) + "_" +
                                    std::get<1>(param.param).name;
                         });
