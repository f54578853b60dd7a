// fpctool --heatmap and --histogram: the pictures are read back with OpenImageIO and checked
// where their content is known by hand (viridis' end colour, bar heights on the log axis).
#include "cli_test_support.h"

#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;
using namespace fpc_cli_test;

struct Picture {
    int width = 0;
    int height = 0;
    std::vector<unsigned char> rgb;

    const unsigned char* at(int x, int y) const
    {
        return &rgb[(size_t(y) * size_t(width) + size_t(x)) * 3];
    }
};

Picture read_picture(const std::string& path)
{
    Picture p;
    auto in = OIIO::ImageInput::open(path);
    EXPECT_TRUE(in) << OIIO::geterror();
    if (!in)
        return p;
    EXPECT_EQ(in->spec().nchannels, 3);
    p.width = in->spec().width;
    p.height = in->spec().height;
    p.rgb.resize(size_t(p.width) * size_t(p.height) * 3);
    EXPECT_TRUE(in->read_image(0, 0, 0, 3, OIIO::TypeDesc::UINT8, p.rgb.data()));
    return p;
}

bool is_colour(const unsigned char* p, int r, int g, int b, int tolerance = 2)
{
    return std::abs(p[0] - r) <= tolerance && std::abs(p[1] - g) <= tolerance &&
           std::abs(p[2] - b) <= tolerance;
}

TEST(FpctoolHeatmap, ColoursEachPixelBySamples)
{
    // tinydeep is 4 x 4 with one sample at pixel (2, 2): enlarged 128 times (512 / 4), the map
    // starts at (16, 56); that pixel gets viridis' top colour (0.993, 0.906, 0.144 -> 253, 231,
    // 37 in 8 bits; fpctool encodes OpenImageIO's linear map with a 2.2 gamma, not the sRGB
    // curve, hence the tolerance), every other one black.
    const std::string dir = test_dir();
    const std::string out = dir + "/heat.png";
    const RunResult run = run_fpctool(dir, {deep("tinydeep.exr"), "--heatmap", out});
    ASSERT_EQ(run.status, 0) << run.err;
    const Picture p = read_picture(out);
    ASSERT_GT(p.width, 16 + 512);
    ASSERT_GT(p.height, 56 + 512);
    for (int py = 0; py < 4; ++py)
        for (int px = 0; px < 4; ++px) {
            const unsigned char* c = p.at(16 + px * 128 + 64, 56 + py * 128 + 64);
            if (px == 2 && py == 2)
                EXPECT_TRUE(is_colour(c, 253, 231, 37, 5))
                    << int(c[0]) << " " << int(c[1]) << " " << int(c[2]);
            else
                EXPECT_TRUE(is_colour(c, 0, 0, 0)) << px << ", " << py;
        }
    // The legend's labels are drawn in light ink to the right of the map.
    int ink = 0;
    for (int y = 56; y < 56 + 512; ++y)
        for (int x = 16 + 512 + 24 + 24; x < p.width; ++x)
            ink += p.at(x, y)[0] > 200;
    EXPECT_GT(ink, 20);
    EXPECT_EQ(listing(dir), std::set<std::string>{"heat.png"});
}

TEST(FpctoolHistogram, BarsStandOnALogAxis)
{
    // tinydeep: 15 empty pixels and 1 pixel with one sample. The axis runs from 10^-0.3 to
    // 10^2 (the power of ten above 15) over the 400 rows above y = 484, so a bar of n pixels
    // rises to 484 - round((log10(n) + 0.3) / 2.3 * 400): 227 for 15, 432 for 1. The two bins
    // fill the 800 columns from x = 90, 400 each.
    const std::string dir = test_dir();
    const std::string out = dir + "/hist.png";
    const RunResult run = run_fpctool(dir, {deep("tinydeep.exr"), "--histogram", out});
    ASSERT_EQ(run.status, 0) << run.err;
    const Picture p = read_picture(out);
    ASSERT_EQ(p.width, 920);
    ASSERT_EQ(p.height, 548);
    const auto bar_top = [&](int x) {
        for (int y = 84; y < 484; ++y)
            if (!is_colour(p.at(x, y), 255, 255, 255, 10))
                return y;
        return -1;
    };
    EXPECT_NEAR(bar_top(90 + 200), 227, 1);
    EXPECT_NEAR(bar_top(90 + 600), 432, 1);
}

TEST(FpctoolPictures, OfDeepImagesOnly)
{
    const std::string dir = test_dir();
    const std::string input = deep("tinydeep.exr");
    expect_failure(run_fpctool(dir, {input, "--flatten", "--heatmap", dir + "/h.png"}), 2,
                   {"--heatmap", "deep"});
    expect_failure(run_fpctool(dir, {input, "--histogram", dir + "/h.nosuchformat"}), 2,
                   {"h.nosuchformat"});
    expect_failure(run_fpctool(dir, {input, "--heatmap:max=lots", dir + "/h.png"}), 2,
                   {"--heatmap:max", "lots"});
    EXPECT_TRUE(listing(dir).empty());
    // Of an image in memory (after --crop) as well as of a file.
    const RunResult cropped = run_fpctool(dir, {input, "--crop", "2x2+2+2", "--heatmap:max=4",
                                                dir + "/c.png", "--histogram", dir + "/c.jpg"});
    ASSERT_EQ(cropped.status, 0) << cropped.err;
    EXPECT_TRUE(fs::exists(dir + "/c.png"));
    EXPECT_TRUE(fs::exists(dir + "/c.jpg"));
}

} // namespace
