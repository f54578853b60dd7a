// fpc::resample against OpenImageIO 2.4's ImageBufAlgo::resize (linked by this test only) and
// hand-computed values; parse_resolution and the window rules against oiiotool's.
#include "test_support.h"

#include <fpc/error.h>
#include <fpc/resample.h>

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>

#include <cmath>
#include <limits>
#include <random>

namespace {

using fpc::Box2i;
using fpc::FlatImage;

Box2i box(int x, int y, int w, int h)
{
    return {x, y, x + w - 1, y + h - 1};
}

/// Premultiplied RGBA noise with a few hard edges (so that negative lobes ring).
FlatImage random_rgba(const Box2i& data, const Box2i& display, uint32_t seed)
{
    FlatImage image(data, display, fpc::make_channel_table({{"R"}, {"G"}, {"B"}, {"A"}}));
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    for (int64_t p = 0; p < image.pixel_count(); ++p) {
        const float a = u(rng) < 0.2f ? 0.0f : u(rng) < 0.3f ? 1.0f : u(rng);
        image.floats(3)[p] = a;
        for (int c = 0; c < 3; ++c)
            image.floats(c)[p] = a * 1.5f * u(rng);
    }
    return image;
}

OIIO::ImageSpec spec_of(const Box2i& data, const Box2i& display, int channels)
{
    OIIO::ImageSpec spec(data.width(), data.height(), channels, OIIO::TypeDesc::FLOAT);
    spec.x = data.xmin;
    spec.y = data.ymin;
    spec.full_x = display.xmin;
    spec.full_y = display.ymin;
    spec.full_width = display.width();
    spec.full_height = display.height();
    return spec;
}

OIIO::ImageBuf to_imagebuf(const FlatImage& image)
{
    OIIO::ImageBuf buf(spec_of(image.data_window(), image.display_window(), image.channel_count()));
    const Box2i& w = image.data_window();
    std::vector<float> pixel(size_t(image.channel_count()));
    for (int y = w.ymin; y <= w.ymax; ++y)
        for (int x = w.xmin; x <= w.xmax; ++x) {
            for (int c = 0; c < image.channel_count(); ++c)
                pixel[size_t(c)] = image.floats(c)[image.pixel_index(x, y)];
            buf.setpixel(x, y, pixel.data(), image.channel_count());
        }
    return buf;
}

FlatImage from_imagebuf(const OIIO::ImageBuf& buf, const std::vector<fpc::Channel>& channels)
{
    const OIIO::ImageSpec& s = buf.spec();
    FlatImage image(box(s.x, s.y, s.width, s.height),
                    box(s.full_x, s.full_y, s.full_width, s.full_height), channels);
    std::vector<float> pixel(size_t(s.nchannels));
    for (int y = s.y; y < s.y + s.height; ++y)
        for (int x = s.x; x < s.x + s.width; ++x) {
            buf.getpixel(x, y, pixel.data(), s.nchannels);
            for (int c = 0; c < s.nchannels; ++c)
                image.floats(c)[image.pixel_index(x, y)] = pixel[size_t(c)];
        }
    return image;
}

/// ImageBufAlgo::resize of `src` into the windows fpc chose.
FlatImage oiio_resize(const FlatImage& src, const FlatImage& like, const std::string& filter,
                      float width)
{
    const OIIO::ImageBuf in = to_imagebuf(src);
    OIIO::ImageBuf out(spec_of(like.data_window(), like.display_window(), src.channel_count()));
    EXPECT_TRUE(OIIO::ImageBufAlgo::resize(out, in, filter, width)) << out.geterror();
    return from_imagebuf(out, src.channels());
}

struct Geometry {
    const char* what;
    Box2i data, display, out_display;
};

/// Shrinking, enlarging, non-square ratios, offset data windows and display origins.
const Geometry k_geometries[] = {
    {"half", box(0, 0, 48, 40), box(0, 0, 48, 40), box(0, 0, 24, 20)},
    {"enlarge 1.75", box(0, 0, 24, 20), box(0, 0, 24, 20), box(0, 0, 42, 35)},
    {"shrink non-square", box(0, 0, 48, 40), box(0, 0, 48, 40), box(0, 0, 30, 32)},
    {"enlarge non-square", box(0, 0, 20, 16), box(0, 0, 20, 16), box(0, 0, 27, 40)},
    {"offset data, shrink", box(7, 5, 38, 37), box(0, 0, 60, 50), box(0, 0, 37, 31)},
    {"offset data, enlarge", box(3, 9, 17, 12), box(0, 0, 25, 25), box(0, 0, 60, 41)},
    {"display origin", box(12, -2, 30, 25), box(10, -4, 48, 40), box(10, -4, 29, 23)},
};

/// Equal ratios on both axes (OpenImageIO's non-separable path needs them).
bool equal_ratios(const Geometry& g)
{
    return int64_t(g.out_display.width()) * g.display.height() ==
           int64_t(g.out_display.height()) * g.display.width();
}

const Geometry k_square_geometries[] = {
    {"half", box(0, 0, 48, 40), box(0, 0, 48, 40), box(0, 0, 24, 20)},
    {"enlarge 1.75", box(0, 0, 24, 20), box(0, 0, 24, 20), box(0, 0, 42, 35)},
    {"offset data 0.6", box(7, 5, 38, 37), box(0, 0, 60, 50), box(0, 0, 36, 30)},
};

constexpr fpc_test::Tolerance k_oiio_tol{1e-5, 0.0};

TEST(Resample, EveryFilterEqualsOiioResize)
{
    uint32_t seed = 1;
    for (const std::string& name : fpc::filter_names()) {
        const bool separable = fpc::make_filter(name).separable();
        for (const Geometry& g : k_geometries) {
            if (!separable && !equal_ratios(g))
                continue;
            const FlatImage src = random_rgba(g.data, g.display, seed++);
            fpc::ResampleOptions options;
            options.filter = fpc::make_filter(name);
            options.display_window = g.out_display;
            const FlatImage got = fpc::resample(src, options);
            const FlatImage ref = oiio_resize(src, got, name, 0.0f);
            EXPECT_TRUE(fpc_test::flat_near(got, ref, k_oiio_tol)) << name << ", " << g.what;
        }
    }
    for (const char* name : {"disk", "radial-lanczos3"})
        for (const Geometry& g : k_square_geometries) {
            const FlatImage src = random_rgba(g.data, g.display, seed++);
            fpc::ResampleOptions options;
            options.filter = fpc::make_filter(name);
            options.display_window = g.out_display;
            const FlatImage got = fpc::resample(src, options);
            EXPECT_TRUE(fpc_test::flat_near(got, oiio_resize(src, got, name, 0.0f), k_oiio_tol))
                << name << ", " << g.what;
        }
}

TEST(Resample, ExplicitWidthsEqualOiioResize)
{
    uint32_t seed = 100;
    for (const char* name : {"gaussian", "lanczos3", "box", "mitchell", "disk"})
        for (float width : {0.8f, 2.5f, 5.0f})
            for (const Geometry& g : k_square_geometries) {
                const FlatImage src = random_rgba(g.data, g.display, seed++);
                fpc::ResampleOptions options;
                options.filter = fpc::make_filter(name, width);
                options.display_window = g.out_display;
                const FlatImage got = fpc::resample(src, options);
                EXPECT_TRUE(
                    fpc_test::flat_near(got, oiio_resize(src, got, name, width), k_oiio_tol))
                    << name << " width " << width << ", " << g.what;
            }
}

TEST(Resample, DefaultFilterIsOiiosChoice)
{
    uint32_t seed = 200;
    for (const Geometry& g : k_geometries) {
        const FlatImage src = random_rgba(g.data, g.display, seed++);
        fpc::ResampleOptions options;
        options.display_window = g.out_display;
        const FlatImage got = fpc::resample(src, options);
        EXPECT_TRUE(fpc_test::flat_near(got, oiio_resize(src, got, "", 0.0f), k_oiio_tol))
            << g.what;
    }
}

TEST(Resample, BoxAtInputResolutionIsTheIdentity)
{
    const FlatImage src = random_rgba(box(3, 4, 20, 13), box(0, 0, 30, 20), 7);
    fpc::ResampleOptions options;
    options.filter = fpc::make_filter("box");
    const FlatImage got = fpc::resample(src, options);
    EXPECT_EQ(got.data_window(), src.data_window());
    EXPECT_EQ(got.display_window(), src.display_window());
    EXPECT_TRUE(fpc_test::flat_near(got, src, {0.0, 0.0}));
}

TEST(Resample, TwoByTwoBoxAveragesByHand)
{
    // 4x2 pixels of one channel to 2x1: each output is the mean of a 2x2 block.
    FlatImage src(box(0, 0, 4, 2), box(0, 0, 4, 2), fpc::make_channel_table({{"A"}}));
    const float values[] = {0.0f, 0.2f, 0.4f, 0.6f, 1.0f, 0.2f, 0.8f, 1.0f};
    std::copy(std::begin(values), std::end(values), src.floats(0));
    fpc::ResampleOptions options;
    options.filter = fpc::make_filter("box");
    options.display_window = box(0, 0, 2, 1);
    const FlatImage got = fpc::resample(src, options);
    ASSERT_EQ(got.data_window(), box(0, 0, 2, 1));
    EXPECT_FLOAT_EQ(got.floats(0)[0], (0.0f + 0.2f + 1.0f + 0.2f) / 4.0f);
    EXPECT_FLOAT_EQ(got.floats(0)[1], (0.4f + 0.6f + 0.8f + 1.0f) / 4.0f);
}

TEST(Resample, EdgesRepeatInsideTheDisplayAndAreEmptyOutsideTheData)
{
    // A constant image whose data window is its display window stays constant under a wide
    // kernel (edge pixels repeat); one whose data window is smaller darkens towards the edge of
    // its data (pixels beyond are empty).
    FlatImage full(box(0, 0, 16, 16), box(0, 0, 16, 16), fpc::make_channel_table({{"A"}}));
    std::fill(full.floats(0), full.floats(0) + full.pixel_count(), 0.5f);
    fpc::ResampleOptions options;
    options.filter = fpc::make_filter("gaussian", 6.0f);
    options.display_window = box(0, 0, 8, 8);
    const FlatImage got = fpc::resample(full, options);
    for (int64_t p = 0; p < got.pixel_count(); ++p)
        ASSERT_NEAR(got.floats(0)[p], 0.5f, 1e-6) << p;

    FlatImage inset(box(4, 4, 8, 8), box(0, 0, 16, 16), fpc::make_channel_table({{"A"}}));
    std::fill(inset.floats(0), inset.floats(0) + inset.pixel_count(), 0.5f);
    const FlatImage dark = fpc::resample(inset, options);
    ASSERT_EQ(dark.data_window(), box(2, 2, 4, 4));
    EXPECT_LT(dark.floats(0)[0], 0.4f); // corner of the data: most taps are empty
    EXPECT_GT(dark.floats(0)[0], 0.0f);
}

TEST(Resample, ClampKeepsValuesInsideTheTapsRange)
{
    // A hard step: lanczos3 rings past both sides of it; with clamp nothing leaves [0, 1].
    FlatImage step(box(0, 0, 32, 4), box(0, 0, 32, 4), fpc::make_channel_table({{"A"}}));
    for (int y = 0; y < 4; ++y)
        for (int x = 0; x < 32; ++x)
            step.floats(0)[step.pixel_index(x, y)] = x < 16 ? 0.0f : 1.0f;
    fpc::ResampleOptions options;
    options.filter = fpc::make_filter("lanczos3");
    options.display_window = box(0, 0, 80, 10);
    const FlatImage rings = fpc::resample(step, options);
    const auto [lo, hi] =
        std::minmax_element(rings.floats(0), rings.floats(0) + rings.pixel_count());
    EXPECT_LT(*lo, -0.01f);
    EXPECT_GT(*hi, 1.01f);
    options.clamp = true;
    const FlatImage clamped = fpc::resample(step, options);
    for (int64_t p = 0; p < clamped.pixel_count(); ++p) {
        ASSERT_GE(clamped.floats(0)[p], 0.0f);
        ASSERT_LE(clamped.floats(0)[p], 1.0f);
        // Where the unclamped value was already inside [0, 1], clamp changes it by rounding at
        // most (a flat region may sum to 1 - 1 ulp, which its taps' range [1, 1] lifts).
        const float v = rings.floats(0)[p];
        if (v >= 0.0f && v <= 1.0f) {
            ASSERT_NEAR(clamped.floats(0)[p], v, 1e-6) << p;
        }
    }
}

TEST(Resample, ZTakesTheFrontTapAndIdsFollowIt)
{
    constexpr float inf = std::numeric_limits<float>::infinity();
    const auto channels = fpc::make_channel_table({{"A"}, {"Z"}, {"id", fpc::PixelType::Uint}});
    FlatImage src(box(0, 0, 6, 1), box(0, 0, 6, 1), channels);
    const float z[] = {5.0f, 2.0f, inf, 7.0f, inf, inf};
    const uint32_t id[] = {1, 2, 0, 4, 0, 0};
    std::copy(std::begin(z), std::end(z), src.floats(1));
    std::copy(std::begin(id), std::end(id), src.uints(2));
    fpc::ResampleOptions options;
    options.filter = fpc::make_filter("box");
    options.display_window = box(0, 0, 3, 1);
    const FlatImage got = fpc::resample(src, options);
    // Pairs (5, 2), (inf, 7), (inf, inf): the smaller Z and its id; an all-empty pair is empty.
    EXPECT_EQ(got.floats(1)[0], 2.0f);
    EXPECT_EQ(got.uints(2)[0], 2u);
    EXPECT_EQ(got.floats(1)[1], 7.0f);
    EXPECT_EQ(got.uints(2)[1], 4u);
    EXPECT_EQ(got.floats(1)[2], inf);
    EXPECT_EQ(got.uints(2)[2], 0u);

    // Without Z the ids come from the heaviest tap (here the first of equal ones).
    FlatImage no_z(box(0, 0, 6, 1), box(0, 0, 6, 1),
                   fpc::make_channel_table({{"A"}, {"id", fpc::PixelType::Uint}}));
    std::copy(std::begin(id), std::end(id), no_z.uints(1));
    const FlatImage got_no_z = fpc::resample(no_z, options);
    EXPECT_EQ(got_no_z.uints(1)[0], 1u);
    EXPECT_EQ(got_no_z.uints(1)[1], 0u);
    EXPECT_EQ(got_no_z.uints(1)[2], 0u);
}

TEST(Resample, ZBackTakesTheBackOfTheTapsThatHaveADepth)
{
    // 6 x 2 pixels to 3 x 1 with a box: each output pixel is a 2 x 2 block (rows, then columns).
    // +inf marks an empty pixel (the flatten's fill); it has no depth and must not win ZBack.
    constexpr float inf = std::numeric_limits<float>::infinity();
    FlatImage src(box(0, 0, 6, 2), box(0, 0, 6, 2),
                  fpc::make_channel_table({{"A"}, {"Z"}, {"ZBack"}}));
    const float z[] = {5.0f, 2.0f, inf, 7.0f, inf, inf, inf, 4.0f, inf, inf, inf, inf};
    const float zback[] = {6.0f, 3.0f, inf, 9.0f, inf, inf, inf, 10.0f, inf, inf, inf, inf};
    std::copy(std::begin(z), std::end(z), src.floats(1));
    std::copy(std::begin(zback), std::end(zback), src.floats(2));
    fpc::ResampleOptions options;
    options.filter = fpc::make_filter("box");
    options.display_window = box(0, 0, 3, 1);
    const FlatImage got = fpc::resample(src, options);
    // Block 0: (5, 6), (2, 3), (inf), (4, 10): Z = min 2, ZBack = max 10.
    EXPECT_EQ(got.floats(1)[0], 2.0f);
    EXPECT_EQ(got.floats(2)[0], 10.0f);
    // Block 1: (inf), (7, 9), (inf), (inf): the one pixel with a depth gives both.
    EXPECT_EQ(got.floats(1)[1], 7.0f);
    EXPECT_EQ(got.floats(2)[1], 9.0f);
    // Block 2: all empty, so empty.
    EXPECT_EQ(got.floats(1)[2], inf);
    EXPECT_EQ(got.floats(2)[2], inf);
}

TEST(Resample, ThreadCountDoesNotChangeTheResult)
{
    const FlatImage src = random_rgba(box(0, 0, 61, 47), box(0, 0, 61, 47), 11);
    for (const char* name : {"lanczos3", "disk"}) {
        fpc::ResampleOptions options;
        options.filter = fpc::make_filter(name);
        options.display_window = box(0, 0, 29, 22);
        const FlatImage one = fpc::resample(src, options, {fpc::Backend::Cpu, 1});
        const FlatImage two = fpc::resample(src, options, {fpc::Backend::Cpu, 2});
        EXPECT_TRUE(fpc_test::flat_near(two, one, {0.0, 0.0})) << name;
    }
}

TEST(Resample, UserTablesRun)
{
    // A separable table equal to triangle 2 gives triangle's result; a 2D table of ones is a box.
    const FlatImage src = random_rgba(box(0, 0, 24, 18), box(0, 0, 24, 18), 21);
    fpc::ResampleOptions options;
    options.display_window = box(0, 0, 12, 9);
    options.filter = fpc::make_filter_table({0.0f, 1.0f, 0.0f}, 2.0f);
    const FlatImage table = fpc::resample(src, options);
    options.filter = fpc::make_filter("triangle");
    EXPECT_TRUE(fpc_test::flat_near(table, fpc::resample(src, options), {1e-6, 0.0}));
    options.filter = fpc::make_filter_table_2d({1, 1, 1, 1}, 2, 2, 1.0f, 1.0f);
    const FlatImage ones = fpc::resample(src, options);
    options.filter = fpc::make_filter("box");
    EXPECT_TRUE(fpc_test::flat_near(ones, fpc::resample(src, options), {1e-6, 0.0}));
}

TEST(Resolution, ParsesSizesAndScalesAsOiiotool)
{
    const Box2i in = box(10, 20, 1920, 1080);
    EXPECT_EQ(fpc::parse_resolution("960x540", in), box(10, 20, 960, 540));
    EXPECT_EQ(fpc::parse_resolution("50%", in), box(10, 20, 960, 540));
    EXPECT_EQ(fpc::parse_resolution("25%x200%", in), box(10, 20, 480, 2160));
    EXPECT_EQ(fpc::parse_resolution("1000x0", in), box(10, 20, 1000, 563)); // 562.5 rounds up
    EXPECT_EQ(fpc::parse_resolution("0x100", in), box(10, 20, 178, 100));   // 177.8
    EXPECT_EQ(fpc::parse_resolution("33.3%", box(0, 0, 100, 10)), box(0, 0, 33, 3));
    for (const char* bad :
         {"", "abc", "0x0", "50", "10x", "x10", "-5x3", "5x-3", "0%", "50%x", "12x12x", "1e3x10"})
        EXPECT_THROW(fpc::parse_resolution(bad, in), fpc::Error) << bad;
}

TEST(Resolution, DataWindowsFollowOiiotool)
{
    // Windows oiiotool 2.4.7 gave for --resize (data WxH+X+Y in the display, to the new size).
    struct Case {
        Box2i data, display, out_display, expected;
    };
    const Case cases[] = {
        {box(10, 20, 64, 48), box(0, 0, 100, 80), box(0, 0, 130, 70), box(13, 17, 84, 42)},
        {box(3, 7, 37, 29), box(0, 0, 50, 41), box(0, 0, 23, 17), box(1, 2, 18, 13)},
        {box(3, 7, 37, 29), box(0, 0, 50, 41), box(0, 0, 71, 90), box(4, 15, 53, 64)},
        {box(-4, -3, 30, 25), box(0, 0, 28, 22), box(0, 0, 17, 31), box(-3, -5, 19, 36)},
        {box(20, 30, 64, 48), box(10, 6, 100, 80), box(10, 6, 50, 40), box(15, 18, 32, 24)},
        {box(20, 30, 64, 48), box(-7, 5, 100, 80), box(-7, 5, 77, 53), box(13, 21, 50, 32)},
    };
    for (const Case& c : cases)
        EXPECT_EQ(fpc::resampled_data_window(c.data, c.display, c.out_display), c.expected);
}

TEST(Resolution, PixelAspectKeepsThePictureShape)
{
    // 1920x1080 square pixels squeezed to 960x1080: each pixel is now twice as wide as tall.
    EXPECT_FLOAT_EQ(fpc::resampled_pixel_aspect(1.0f, box(0, 0, 1920, 1080), box(0, 0, 960, 1080)),
                    2.0f);
    EXPECT_FLOAT_EQ(fpc::resampled_pixel_aspect(2.0f, box(0, 0, 100, 100), box(0, 0, 50, 50)),
                    2.0f);
    // A 2:1 anamorphic 1024x858 desqueezed to 2048x858: 2 * (1024/2048) / (858/858) = 1.
    EXPECT_FLOAT_EQ(fpc::resampled_pixel_aspect(2.0f, box(0, 0, 1024, 858), box(0, 0, 2048, 858)),
                    1.0f);
    // 1920x1080 of aspect 1 to 640x480: (1920/640) / (1080/480) = 3 / 2.25 = 4/3.
    EXPECT_FLOAT_EQ(fpc::resampled_pixel_aspect(1.0f, box(0, 0, 1920, 1080), box(0, 0, 640, 480)),
                    4.0f / 3.0f);
    // The origin does not matter, only the sizes: 2 * (10/20) / (10/10) = 1.
    EXPECT_FLOAT_EQ(fpc::resampled_pixel_aspect(2.0f, box(-5, 7, 10, 10), box(3, -2, 20, 10)),
                    1.0f);
}

TEST(Resolution, PixelAspectOfAUniformScaleRoundedToWholePixelsIsKept)
{
    // 65x43 at 50%: int(32.5 + 0.5) x int(21.5 + 0.5) = 33x22. The sides differ from half the
    // input by rounding only, so the aspect stays 2 (the ratio of the grids would be
    // 2 * (65/33) / (43/22) = 2.0155).
    EXPECT_FLOAT_EQ(fpc::resampled_pixel_aspect(2.0f, box(0, 0, 65, 43), box(0, 0, 33, 22)), 2.0f);
    // 1024x576 to 1000x0: 1000 x int(562.5 + 0.5) = 1000x563, the scale 1000/1024 on both sides.
    EXPECT_FLOAT_EQ(fpc::resampled_pixel_aspect(2.0f, box(0, 0, 1024, 576), box(0, 0, 1000, 563)),
                    2.0f);
    // 3x3 to 2x1 is no scale of 3x3 (s in [0.5, 0.833) for the width, [0.167, 0.5) for the
    // height): 1 * (3/2) / (3/1) = 0.5.
    EXPECT_FLOAT_EQ(fpc::resampled_pixel_aspect(1.0f, box(0, 0, 3, 3), box(0, 0, 2, 1)), 0.5f);
    // 2x1 to 3x2 is 150% (3 = int(3 + 0.5), 2 = int(1.5 + 0.5)): kept.
    EXPECT_FLOAT_EQ(fpc::resampled_pixel_aspect(1.5f, box(0, 0, 2, 1), box(0, 0, 3, 2)), 1.5f);
    // The sizes parse_resolution gives for S% and Wx0 always keep it.
    const fpc::Box2i plate = box(0, 0, 1023, 857);
    for (const char* res : {"50%", "33.3%", "17%", "1000x0", "0x500", "2048x0"})
        EXPECT_FLOAT_EQ(fpc::resampled_pixel_aspect(2.0f, plate, fpc::parse_resolution(res, plate)),
                        2.0f)
            << res;
}

TEST(Resample, EmptyDisplayWindowIsRejected)
{
    FlatImage empty(Box2i{}, Box2i{}, fpc::make_channel_table({{"A"}}));
    EXPECT_THROW(fpc::resample(empty, {}), fpc::Error);
}

} // namespace
