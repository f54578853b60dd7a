// fpc::resample on the GPU (Backend::Cuda) equals the CPU's (Backend::Cpu, itself tested against
// OpenImageIO's resize in tests/core/resample_test.cpp) for every filter at several widths and
// geometries, with and without clamp, on colour, alpha, Z, ZBack and ids. Tolerance:
// |gpu - cpu| <= 1e-5 + 1e-5 |cpu| on colour and alpha (both sum in double from the same
// weights; the device's sinf and fma differ from the host's in the last bits), exactly on Z,
// ZBack (+inf included) and ids (the same tap is chosen). Skips where no CUDA device is usable.
#include "require_cuda.h"
#include "test_support.h"

#include <fpc/error.h>
#include <fpc/exec.h>
#include <fpc/filter.h>
#include <fpc/resample.h>

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

namespace {

using fpc::Box2i;
using fpc::FlatImage;

constexpr fpc_test::Tolerance k_cpu_gpu{1e-5, 1e-5};
constexpr fpc::Exec k_cpu{fpc::Backend::Cpu, 0};
constexpr fpc::Exec k_cuda{fpc::Backend::Cuda, 0};

Box2i box(int x, int y, int w, int h)
{
    return {x, y, x + w - 1, y + h - 1};
}

/// Premultiplied RGBA with hard edges (negative lobes ring), Z with +inf (no depth) on a tenth
/// of the pixels, ZBack behind Z or +inf, and ids.
FlatImage random_flat(const Box2i& data, const Box2i& display, uint32_t seed)
{
    FlatImage image(
        data, display,
        fpc::make_channel_table(
            {{"R"}, {"G"}, {"B"}, {"A"}, {"Z"}, {"ZBack"}, {"id", fpc::PixelType::Uint}}));
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    constexpr float inf = std::numeric_limits<float>::infinity();
    for (int64_t p = 0; p < image.pixel_count(); ++p) {
        const float a = u(rng) < 0.2f ? 0.0f : u(rng) < 0.3f ? 1.0f : u(rng);
        image.floats(3)[p] = a;
        for (int c = 0; c < 3; ++c)
            image.floats(c)[p] = a * 1.5f * u(rng);
        const bool depth = u(rng) >= 0.1f;
        // Few distinct depths, so that taps tie and the first must win on both sides.
        image.floats(4)[p] = depth ? float(int(u(rng) * 8.0f)) : inf;
        image.floats(5)[p] = depth && u(rng) < 0.7f ? image.floats(4)[p] + u(rng) : inf;
        image.uints(6)[p] = uint32_t(rng() % 1000);
    }
    return image;
}

struct Geometry {
    const char* what;
    Box2i data, display, out_display;
};

/// Shrink, enlarge, 50%, non-integer and non-square ratios, data window != display window.
const Geometry k_geometries[] = {
    {"50%", box(0, 0, 48, 40), box(0, 0, 48, 40), box(0, 0, 24, 20)},
    {"enlarge 1.75", box(0, 0, 24, 20), box(0, 0, 24, 20), box(0, 0, 42, 35)},
    {"shrink 0.6", box(0, 0, 45, 40), box(0, 0, 45, 40), box(0, 0, 27, 24)},
    {"shrink non-square", box(0, 0, 48, 40), box(0, 0, 48, 40), box(0, 0, 30, 32)},
    {"enlarge non-square", box(0, 0, 20, 16), box(0, 0, 20, 16), box(0, 0, 27, 40)},
    {"offset data, shrink", box(7, 5, 38, 37), box(0, 0, 60, 50), box(0, 0, 37, 31)},
    {"offset data, enlarge", box(3, 9, 17, 12), box(0, 0, 25, 25), box(0, 0, 60, 41)},
    {"display origin", box(12, -2, 30, 25), box(10, -4, 48, 40), box(10, -4, 29, 23)},
};

::testing::AssertionResult gpu_equals_cpu(const FlatImage& src, const fpc::ResampleOptions& options)
{
    const FlatImage cpu = fpc::resample(src, options, k_cpu);
    const FlatImage gpu = fpc::resample(src, options, k_cuda);
    if (!(gpu.data_window() == cpu.data_window()) ||
        !(gpu.display_window() == cpu.display_window()))
        return ::testing::AssertionFailure() << "windows differ";
    return fpc_test::flat_near(gpu, cpu, k_cpu_gpu);
}

TEST(CudaResample, EveryFilterAtSeveralWidthsEqualsCpu)
{
    FPC_REQUIRE_CUDA();
    uint32_t seed = 1;
    for (const Geometry& g : k_geometries) {
        const FlatImage src = random_flat(g.data, g.display, seed++);
        for (const std::string& name : fpc::filter_names())
            for (float width : {0.0f, 1.5f, 3.7f})
                for (bool clamp : {false, true}) {
                    fpc::ResampleOptions options;
                    options.filter = fpc::make_filter(name, width);
                    options.display_window = g.out_display;
                    options.clamp = clamp;
                    EXPECT_TRUE(gpu_equals_cpu(src, options))
                        << g.what << ", " << name << " width " << width << (clamp ? ", clamp" : "");
                }
    }
}

TEST(CudaResample, DefaultFilterAndExplicitDataWindowEqualCpu)
{
    FPC_REQUIRE_CUDA();
    const FlatImage src = random_flat(box(0, 0, 40, 30), box(0, 0, 40, 30), 11);
    for (const char* size : {"50%", "130%", "33x41"}) {
        fpc::ResampleOptions options;
        options.display_window = fpc::parse_resolution(size, src.display_window());
        EXPECT_TRUE(gpu_equals_cpu(src, options)) << size;
        // An output data window wider than the image's: its border reads empty pixels.
        options.data_window =
            box(-3, -2, options.display_window.width() + 6, options.display_window.height() + 4);
        EXPECT_TRUE(gpu_equals_cpu(src, options)) << size << ", wide data window";
    }
}

TEST(CudaResample, UserTablesEqualCpu)
{
    FPC_REQUIRE_CUDA();
    const FlatImage src = random_flat(box(2, 1, 36, 30), box(0, 0, 40, 34), 21);
    const fpc::Filter tables[] = {
        fpc::make_filter_table({0.0f, 0.3f, 1.0f, 0.3f, 0.0f}, 3.0f),
        fpc::make_filter_table({-0.1f, 0.5f, 1.0f, 0.5f, -0.1f}, 4.0f),
        fpc::make_filter_table_2d({0, 1, 0, 1, 2, 1, 0, 1, 0}, 3, 3, 2.5f, 2.5f),
        fpc::make_filter_table_2d({0, 0.5f, 1, 0.5f, 0, 1, 2, 1}, 4, 2, 3.0f, 2.0f),
    };
    for (const fpc::Filter& filter : tables)
        for (const char* size : {"50%", "175%", "61%x83%"}) {
            fpc::ResampleOptions options;
            options.filter = filter;
            options.display_window = fpc::parse_resolution(size, src.display_window());
            EXPECT_TRUE(gpu_equals_cpu(src, options))
                << (filter.separable() ? "1D" : "2D") << " table " << filter.width() << ", "
                << size;
        }
}

TEST(CudaResample, BoxAtInputResolutionIsTheIdentity)
{
    FPC_REQUIRE_CUDA();
    // Each output pixel has one tap, of weight 1 (1.0 * v in double is v): the input exactly,
    // but for the ids of pixels without depth (Z +inf): no tap gave a Z, so they are 0
    // (resample.h), on the CPU as well.
    const FlatImage src = random_flat(box(3, 2, 31, 17), box(0, 0, 40, 20), 31);
    FlatImage want = random_flat(box(3, 2, 31, 17), box(0, 0, 40, 20), 31);
    const int z = src.find_channel("Z"), id = src.find_channel("id");
    for (int64_t p = 0; p < want.pixel_count(); ++p)
        if (want.floats(z)[p] == std::numeric_limits<float>::infinity())
            want.uints(id)[p] = 0u;
    fpc::ResampleOptions options;
    options.filter = fpc::make_filter("box");
    const FlatImage gpu = fpc::resample(src, options, k_cuda);
    ASSERT_EQ(gpu.data_window(), src.data_window());
    EXPECT_TRUE(fpc_test::flat_near(gpu, want, {}));
    EXPECT_TRUE(fpc_test::flat_near(fpc::resample(src, options, k_cpu), want, {}));
}

TEST(CudaResample, EmptyInputDataWindowGivesEmptyPixels)
{
    FPC_REQUIRE_CUDA();
    // No input pixel: every tap reads an empty pixel. Colour and alpha 0, Z and ZBack +inf (no
    // depth), ids 0; and the CPU says the same.
    const FlatImage src = random_flat(Box2i{}, box(0, 0, 16, 16), 41);
    fpc::ResampleOptions options;
    options.filter = fpc::make_filter("lanczos3");
    options.display_window = box(0, 0, 8, 8);
    options.data_window = box(0, 0, 8, 8);
    const FlatImage gpu = fpc::resample(src, options, k_cuda);
    ASSERT_EQ(gpu.pixel_count(), 64);
    for (int64_t p = 0; p < gpu.pixel_count(); ++p) {
        for (int c = 0; c < 4; ++c)
            ASSERT_EQ(gpu.floats(c)[p], 0.0f) << p;
        ASSERT_EQ(gpu.floats(4)[p], std::numeric_limits<float>::infinity()) << p;
        ASSERT_EQ(gpu.floats(5)[p], std::numeric_limits<float>::infinity()) << p;
        ASSERT_EQ(gpu.uints(6)[p], 0u) << p;
    }
    EXPECT_TRUE(gpu_equals_cpu(src, options));
}

} // namespace
