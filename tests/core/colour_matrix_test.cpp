// FlattenOptions::colour_matrix (colour_matrix.h) on the CPU: a flatten with a matrix equals the
// matrix applied by hand (in double, by the test) to the reference flatten without one, on every
// random suite, under both schedules, in bands and through flatten_filtered; and the reference
// flatten, which applies the matrix to every sample before compositing, agrees (the linearity
// the finish relies on).
#include "random_deep.h"
#include "random_suites.h"
#include "test_support.h"

#include <fpc/error.h>
#include <fpc/flatten.h>
#include <fpc/flatten_reference.h>
#include <fpc/resample.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <string>

using namespace fpc;
using fpc_test::Alphas;
using fpc_test::RandomSuite;

namespace {

/// Float rounding of the output, as for the plain flatten (flatten_test.cpp).
constexpr fpc_test::Tolerance k_tolerance{1e-5, 1e-5};

/// OpenColorIO 2.1's ACEScg to linear Rec.709 matrix (what fpctool folds into a flatten).
ColourMatrix acescg_to_rec709()
{
    ColourMatrix matrix;
    matrix.m = {1.705051,  -0.621792, -0.083259, -0.130256, 1.140805,
                -0.010548, -0.024003, -0.128969, 1.152972};
    return matrix;
}

FlattenOptions with_matrix(Schedule schedule = Schedule::Auto)
{
    FlattenOptions options;
    options.schedule = schedule;
    options.colour_matrix = acescg_to_rec709();
    return options;
}

FlatImage cpu_flatten(const DeepImage& deep, const FlattenOptions& options)
{
    FlatImage flat = make_flat_image(deep, options);
    flatten(flat, deep, options, Exec{Backend::Cpu, 0});
    return flat;
}

/// The reference flatten, then the matrix by hand.
FlatImage converted_reference(const DeepImage& deep)
{
    FlatImage ref = fpc_test::reference_of(deep);
    fpc_test::multiply_by_matrix(ref, acescg_to_rec709().m);
    return ref;
}

bool shares_one_alpha(const RandomSuite& suite)
{
    return suite.options.alphas == Alphas::Single || suite.options.alphas == Alphas::Layered;
}

class ColourMatrixSuite : public ::testing::TestWithParam<RandomSuite> {};

} // namespace

TEST_P(ColourMatrixSuite, BothSchedulesEqualTheMatrixOfTheReference)
{
    const DeepImage deep = fpc_test::random_deep(GetParam().options);
    if (!shares_one_alpha(GetParam())) {
        // R, G and B composite with their own alphas: the matrix would not commute.
        EXPECT_THROW(cpu_flatten(deep, with_matrix()), Error);
        return;
    }
    const FlatImage ref = converted_reference(deep);
    for (Schedule schedule : {Schedule::Pixel, Schedule::Fragment})
        EXPECT_TRUE(fpc_test::flat_near(cpu_flatten(deep, with_matrix(schedule)), ref, k_tolerance))
            << to_string(schedule);
}

TEST_P(ColourMatrixSuite, ReferenceOnConvertedSamplesEqualsTheMatrixOfTheComposite)
{
    if (!shares_one_alpha(GetParam()))
        GTEST_SKIP() << "R, G, B have their own alphas";
    const DeepImage deep = fpc_test::random_deep(GetParam().options);
    FlatImage ref = make_flat_image(deep);
    flatten_reference(ref, deep, with_matrix());
    EXPECT_TRUE(fpc_test::flat_near(ref, converted_reference(deep), k_tolerance));
}

INSTANTIATE_TEST_SUITE_P(Random, ColourMatrixSuite, ::testing::ValuesIn(fpc_test::random_suites()),
                         [](const ::testing::TestParamInfo<RandomSuite>& suite) {
                             return std::string(suite.param.name);
                         });

TEST(ColourMatrix, HandComputedPixel)
{
    // Front: A 0.5, R 0.5; behind it: A 1, G 1. Composite: A 1, R 0.5, G (1 - 0.5) * 1 = 0.5,
    // B 0. The matrix [1 2 0; 0 1 0; 0 0 1] gives R 0.5 + 2 * 0.5 = 1.5, G 0.5, B 0.
    const DeepImage deep = fpc_test::make_deep({{"R", PixelType::Float},
                                                {"G", PixelType::Float},
                                                {"B", PixelType::Float},
                                                {"A", PixelType::Float},
                                                {"Z", PixelType::Float}},
                                               {{{0.5, 0, 0, 0.5, 1}, {0, 1, 0, 1, 2}}});
    FlattenOptions options;
    options.colour_matrix = ColourMatrix{};
    options.colour_matrix->m = {1, 2, 0, 0, 1, 0, 0, 0, 1};
    const FlatImage flat = cpu_flatten(deep, options);
    EXPECT_FLOAT_EQ(flat.floats(flat.find_channel("R"))[0], 1.5f);
    EXPECT_FLOAT_EQ(flat.floats(flat.find_channel("G"))[0], 0.5f);
    EXPECT_FLOAT_EQ(flat.floats(flat.find_channel("B"))[0], 0.0f);
    EXPECT_FLOAT_EQ(flat.floats(flat.find_channel("A"))[0], 1.0f);
}

TEST(ColourMatrix, BandsConvertOnlyTheirOwnRows)
{
    fpc_test::RandomDeepOptions o;
    o.width = 13;
    o.height = 11;
    const DeepImage deep = fpc_test::random_deep(o);
    FlatImage banded = make_flat_image(deep);
    const Box2i& w = deep.data_window();
    for (int y = w.ymin; y <= w.ymax; y += 3)
        flatten(banded, fpc_test::band_of(deep, y, std::min(w.ymax, y + 2)), with_matrix(),
                Exec{Backend::Cpu, 0});
    EXPECT_TRUE(fpc_test::flat_near(banded, converted_reference(deep), k_tolerance));
}

TEST(ColourMatrix, FilteredFlattensConvertOnce)
{
    fpc_test::RandomDeepOptions o;
    o.width = 16;
    o.height = 12;
    const DeepImage deep = fpc_test::random_deep(o);
    for (const char* filter : {"box", "gaussian"}) { // the merged form, then flatten + resample
        ResampleOptions resample_options;
        resample_options.filter = make_filter(filter);
        resample_options.display_window = Box2i{0, 0, 7, 5};
        const Exec exec{Backend::Cpu, 0};
        FlatImage plain = flatten_filtered(deep, resample_options, {}, exec);
        fpc_test::multiply_by_matrix(plain, acescg_to_rec709().m);
        EXPECT_TRUE(fpc_test::flat_near(
            flatten_filtered(deep, resample_options, with_matrix(), exec), plain, k_tolerance))
            << filter;
    }
}

TEST(ColourMatrix, ChannelsThatDoNotCompositeAreRejected)
{
    fpc_test::RandomDeepOptions o;
    o.width = 4;
    o.height = 4;
    const DeepImage deep = fpc_test::random_deep(o);
    FlattenOptions missing = with_matrix();
    missing.colour_matrix->channels = {"R", "G", "X"};
    EXPECT_THROW(cpu_flatten(deep, missing), Error);
    FlattenOptions alpha = with_matrix();
    alpha.colour_matrix->channels = {"R", "G", "A"};
    EXPECT_THROW(cpu_flatten(deep, alpha), Error);
    FlattenOptions picked = with_matrix();
    picked.channel_rules = parse_policy_rules("G=max");
    try {
        cpu_flatten(deep, picked);
        ADD_FAILURE() << "a matrix over a max-policy channel was accepted";
    } catch (const Error& e) {
        EXPECT_EQ(e.code(), ErrorCode::InvalidArgument);
        EXPECT_NE(std::string(e.what()).find("\"G\""), std::string::npos) << e.what();
    }
    // colour_matrix_applies says beforehand what flatten accepts.
    for (const FlattenOptions* rejected : {&missing, &alpha, &picked})
        EXPECT_FALSE(colour_matrix_applies(deep.channels(), *rejected));
    EXPECT_TRUE(colour_matrix_applies(deep.channels(), with_matrix()));
    FlattenOptions other_rule = with_matrix();
    other_rule.channel_rules = parse_policy_rules("A=max"); // R, G, B still composite
    EXPECT_TRUE(colour_matrix_applies(deep.channels(), other_rule));
    EXPECT_NO_THROW(cpu_flatten(deep, other_rule));
}
