// Every CPU schedule equals the reference flatten (SPEC.md) on random deep images.
#include "random_deep.h"
#include "random_suites.h"
#include "test_support.h"

#include <fpc/error.h>
#include <fpc/flatten.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <ostream>
#include <string>
#include <vector>

using namespace fpc;
using fpc_test::Alphas;
using fpc_test::RandomDeepOptions;
using fpc_test::RandomSuite;

namespace {

/// Schedules agree with the double-precision reference to float rounding of the output.
constexpr fpc_test::Tolerance k_tolerance{1e-5, 1e-5};

FlatImage flatten_with(const DeepImage& deep, Schedule schedule, int threads)
{
    FlatImage flat = make_flat_image(deep);
    FlattenOptions options;
    options.schedule = schedule;
    Exec exec;
    exec.backend = Backend::Cpu;
    exec.threads = threads;
    flatten(flat, deep, options, exec);
    return flat;
}

class FlattenSuite : public ::testing::TestWithParam<RandomSuite> {};

} // namespace

TEST_P(FlattenSuite, PixelScheduleEqualsReference)
{
    const DeepImage deep = fpc_test::random_deep(GetParam().options);
    EXPECT_TRUE(fpc_test::flat_near(flatten_with(deep, Schedule::Pixel, 0),
                                    fpc_test::reference_of(deep), k_tolerance));
}

TEST_P(FlattenSuite, FragmentScheduleEqualsReference)
{
    const DeepImage deep = fpc_test::random_deep(GetParam().options);
    EXPECT_TRUE(fpc_test::flat_near(flatten_with(deep, Schedule::Fragment, 0),
                                    fpc_test::reference_of(deep), k_tolerance));
}

TEST_P(FlattenSuite, AutoScheduleEqualsReference)
{
    const DeepImage deep = fpc_test::random_deep(GetParam().options);
    EXPECT_TRUE(fpc_test::flat_near(flatten_with(deep, Schedule::Auto, 0),
                                    fpc_test::reference_of(deep), k_tolerance));
}

TEST_P(FlattenSuite, ResultDoesNotDependOnThreadsOrBands)
{
    const DeepImage deep = fpc_test::random_deep(GetParam().options);
    for (Schedule schedule : {Schedule::Pixel, Schedule::Fragment}) {
        const FlatImage one_thread = flatten_with(deep, schedule, 1);
        EXPECT_TRUE(fpc_test::flat_near(flatten_with(deep, schedule, 2), one_thread, {}))
            << to_string(schedule);
        // Bands of 1, 3 and 7 rows into one destination give the same image.
        for (int rows : {1, 3, 7}) {
            FlatImage banded = make_flat_image(deep);
            const Box2i& w = deep.data_window();
            for (int y = w.ymin; y <= w.ymax; y += rows) {
                FlattenOptions options;
                options.schedule = schedule;
                flatten(banded, fpc_test::band_of(deep, y, std::min(w.ymax, y + rows - 1)), options,
                        Exec{Backend::Cpu, 2});
            }
            EXPECT_TRUE(fpc_test::flat_near(banded, one_thread, k_tolerance))
                << to_string(schedule) << " in bands of " << rows;
        }
    }
}

INSTANTIATE_TEST_SUITE_P(Random, FlattenSuite, ::testing::ValuesIn(fpc_test::random_suites()),
                         [](const ::testing::TestParamInfo<RandomSuite>& suite) {
                             return std::string(suite.param.name);
                         });

TEST(FlattenSchedule, AutoPicksFragmentForALongTail)
{
    RandomDeepOptions o;
    o.width = 64;
    o.height = 64;
    o.mean_samples = 2;
    o.big_pixel_samples = 5000;
    EXPECT_EQ(choose_schedule(fpc_test::random_deep(o), SchedulePolicy{}), Schedule::Fragment);
    o.big_pixel_samples = 0;
    EXPECT_EQ(choose_schedule(fpc_test::random_deep(o), SchedulePolicy{}), Schedule::Pixel);
}

TEST(FlattenErrors, ColourWithoutAlphaIsAMissingChannel)
{
    const Box2i w{0, 0, 1, 1};
    DeepImage deep(w, w, make_channel_table({{"R", PixelType::Half}, {"Z", PixelType::Float}}));
    const uint32_t counts[4] = {1, 0, 0, 0};
    deep.set_sample_counts(counts);
    FlatImage flat = make_flat_image(deep);
    try {
        flatten(flat, deep, {}, Exec{Backend::Cpu, 1});
        FAIL() << "expected an error";
    } catch (const Error& e) {
        EXPECT_EQ(e.code(), ErrorCode::MissingChannel);
        EXPECT_NE(std::string(e.what()).find("\"R\""), std::string::npos) << e.what();
    }
}
