// FlattenOptions::colour_matrix on the GPU (finish_pvt.cuh's colour_matrix_kernel): the CUDA
// flatten with a matrix equals the matrix applied by hand (in double, by the test) to the
// reference flatten without one, on every random suite whose R, G, B share one alpha, under
// every schedule (the fused PPC pass, FPC, the general path), with non-default options (the
// separate finish kernel, the filtered z mode among them), in bands, and through
// flatten_filtered (against the CPU's without a matrix, converted by hand). Tolerance as for the
// plain CUDA flatten (flatten_cuda_test.cpp). Skips where no CUDA device is usable.
#include "cuda/device.h"
#include "cuda/flatten_cuda.h"
#include "random_deep.h"
#include "random_suites.h"
#include "test_support.h"

#include <fpc/error.h>
#include <fpc/exec.h>
#include <fpc/flatten.h>
#include <fpc/flatten_reference.h>
#include <fpc/resample.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <string>
#include <vector>

using namespace fpc;
using fpc_test::Alphas;
using fpc_test::RandomSuite;

namespace {

constexpr fpc_test::Tolerance k_tolerance{1e-5, 1e-5};

/// OpenColorIO 2.1's ACEScg to linear Rec.709 matrix.
ColourMatrix acescg_to_rec709()
{
    ColourMatrix matrix;
    matrix.m = {1.705051,  -0.621792, -0.083259, -0.130256, 1.140805,
                -0.010548, -0.024003, -0.128969, 1.152972};
    return matrix;
}

FlatImage cuda_flatten(const DeepImage& deep, FlattenOptions options)
{
    options.colour_matrix = acescg_to_rec709();
    FlatImage flat = make_flat_image(deep, options);
    flatten(flat, deep, options, Exec{Backend::Cuda, 0});
    return flat;
}

/// The reference flatten under `options` (without the matrix), then the matrix by hand.
FlatImage converted_reference(const DeepImage& deep, const FlattenOptions& options)
{
    FlatImage ref = fpc_test::reference_of(deep, options);
    fpc_test::multiply_by_matrix(ref, acescg_to_rec709().m);
    return ref;
}

/// flatten_option_cases() with R, G, B left composited: the separate finish
/// kernel then runs before the matrix.
std::vector<fpc_test::OptionCase> options_beside_the_matrix()
{
    std::vector<fpc_test::OptionCase> cases;
    for (fpc_test::OptionCase option_case : fpc_test::flatten_option_cases()) {
        if (!option_case.options.channel_rules.empty())
            option_case.options.channel_rules =
                parse_policy_rules("*A*=max,id=max,Z=min,ZBack=max"); // R, G, B composite
        cases.push_back(option_case);
    }
    return cases;
}

class CudaColourMatrixSuite : public ::testing::TestWithParam<RandomSuite> {
protected:
    void SetUp() override
    {
        if (fpc::cuda::usable_device_count() == 0)
            GTEST_SKIP() << "no CUDA device: skipped";
        const Alphas alphas = GetParam().options.alphas;
        if (alphas != Alphas::Single && alphas != Alphas::Layered)
            GTEST_SKIP() << "R, G, B have their own alphas (rejected: colour_matrix_test.cpp)";
    }
};

} // namespace

TEST_P(CudaColourMatrixSuite, EveryScheduleEqualsTheMatrixOfTheReference)
{
    const DeepImage deep = fpc_test::random_deep(GetParam().options);
    const FlatImage ref = converted_reference(deep, {});
    for (Schedule schedule : {Schedule::Pixel, Schedule::Fragment, Schedule::Auto}) {
        FlattenOptions options;
        options.schedule = schedule;
        EXPECT_TRUE(fpc_test::flat_near(cuda_flatten(deep, options), ref, k_tolerance))
            << to_string(schedule);
    }
}

TEST_P(CudaColourMatrixSuite, WithOtherOptionsEqualsTheMatrixOfTheReference)
{
    const DeepImage deep = fpc_test::random_deep(GetParam().options);
    for (const fpc_test::OptionCase& option_case : options_beside_the_matrix())
        EXPECT_TRUE(fpc_test::flat_near(cuda_flatten(deep, option_case.options),
                                        converted_reference(deep, option_case.options),
                                        k_tolerance))
            << option_case.name;
}

INSTANTIATE_TEST_SUITE_P(Random, CudaColourMatrixSuite,
                         ::testing::ValuesIn(fpc_test::random_suites()),
                         [](const ::testing::TestParamInfo<RandomSuite>& suite) {
                             return std::string(suite.param.name);
                         });

TEST(CudaColourMatrix, BandsConvertOnlyTheirOwnRows)
{
    if (fpc::cuda::usable_device_count() == 0)
        GTEST_SKIP() << "no CUDA device: skipped";
    fpc_test::RandomDeepOptions o;
    o.width = 13;
    o.height = 11;
    const DeepImage deep = fpc_test::random_deep(o);
    FlattenOptions options;
    options.colour_matrix = acescg_to_rec709();
    FlatImage banded = make_flat_image(deep);
    const Box2i& w = deep.data_window();
    for (int y = w.ymin; y <= w.ymax; y += 3)
        cuda::flatten(banded, fpc_test::band_of(deep, y, std::min(w.ymax, y + 2)), options);
    EXPECT_TRUE(fpc_test::flat_near(banded, converted_reference(deep, {}), k_tolerance));
}

TEST(CudaColourMatrix, FilteredFlattensConvertOnce)
{
    // flatten_filtered on the GPU composites with the matrix in the finish, then filters: equal
    // to the CPU's flatten_filtered without a matrix, converted by hand.
    if (fpc::cuda::usable_device_count() == 0)
        GTEST_SKIP() << "no CUDA device: skipped";
    fpc_test::RandomDeepOptions o;
    o.width = 16;
    o.height = 12;
    const DeepImage deep = fpc_test::random_deep(o);
    FlattenOptions options;
    options.colour_matrix = acescg_to_rec709();
    for (const char* filter : {"box", "gaussian"}) {
        ResampleOptions resample_options;
        resample_options.filter = make_filter(filter);
        resample_options.display_window = Box2i{0, 0, 7, 5};
        FlatImage want = flatten_filtered(deep, resample_options, {}, Exec{Backend::Cpu, 0});
        fpc_test::multiply_by_matrix(want, acescg_to_rec709().m);
        EXPECT_TRUE(fpc_test::flat_near(
            flatten_filtered(deep, resample_options, options, Exec{Backend::Cuda, 0}), want,
            k_tolerance))
            << filter;
    }
}

TEST(CudaColourMatrix, MatrixOverAPickedChannelIsRejected)
{
    if (fpc::cuda::usable_device_count() == 0)
        GTEST_SKIP() << "no CUDA device: skipped";
    fpc_test::RandomDeepOptions o;
    o.width = 4;
    o.height = 4;
    const DeepImage deep = fpc_test::random_deep(o);
    FlattenOptions options;
    options.colour_matrix = acescg_to_rec709();
    options.channel_rules = parse_policy_rules("B=min");
    FlatImage flat = make_flat_image(deep, options);
    EXPECT_THROW(cuda::flatten(flat, deep, options), Error);
}
