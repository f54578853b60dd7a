// fpctool's pixel aspect ratio through resampling (--flatten:res=/:filter= and --resize): the
// output's pixelAspectRatio keeps the picture's shape on screen (resampled_pixel_aspect), in EXR
// and in other formats (OpenImageIO's "PixelAspectRatio"), while the pixels stay those of
// `oiiotool IN --flatten --resize:filter=F GEOM`. Expected aspects are worked by hand; the
// aspects are read back with OpenImageIO, the input is given its aspect by oiiotool.
#include "cli_test_support.h"
#include "subpixel_samples.h"
#include "test_support.h"

#include <fpc/exr_reader.h>
#include <fpc/exr_writer.h>
#include <fpc/flat_image.h>

#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace {

using namespace fpc_cli_test;

RunResult run_oiiotool(const std::string& dir, const std::vector<std::string>& args)
{
    return run_program(dir, OIIOTOOL_PATH, args);
}

/// The PixelAspectRatio OpenImageIO reads from `path` (1 when the file stores none).
float pixel_aspect(const std::string& path)
{
    auto in = OIIO::ImageInput::open(path);
    EXPECT_TRUE(in) << path << ": " << OIIO::geterror();
    return in ? in->spec().get_float_attribute("PixelAspectRatio", 1.0f) : 0.0f;
}

/// A 2:1 anamorphic deep plate: tests/data/deep/representativeDeepImage.exr (150 x 100, display
/// window = data window; oiiotool's flatten of it equals fpctool's) with pixelAspectRatio 2,
/// set by oiiotool.
std::string anamorphic_plate(const std::string& dir)
{
    const std::string path = dir + "/plate.deep.exr";
    const RunResult run = run_oiiotool(dir, {deep("representativeDeepImage.exr"), "--attrib",
                                             "PixelAspectRatio", "2.0", "-o", path});
    EXPECT_EQ(run.status, 0) << run.err;
    EXPECT_TRUE(fpc::read_exr_parts(path).at(0).deep);
    EXPECT_EQ(pixel_aspect(path), 2.0f);
    return path;
}

struct Case {
    std::vector<std::string> fpctool;  ///< commands after the input
    std::vector<std::string> oiiotool; ///< the same after the input and --flatten
    int width, height;                 ///< the output display window's size
    float aspect;                      ///< the pixel aspect that keeps the shape, by hand
};

// The plate is 150 x 100 pixels of aspect 2: on screen 300 x 100, a shape of 3.
const std::vector<Case> k_cases = {
    // Uniform scales keep the aspect: 75 x 50 at 2 is 150 x 50 on screen, still 3.
    {{"--flatten:res=50%"}, {"--resize", "50%"}, 75, 50, 2.0f},
    {{"--flatten", "--resize:filter=box", "50%"}, {"--resize:filter=box", "50%"}, 75, 50, 2.0f},
    // 33.3%: int(49.95 + 0.5) x int(33.3 + 0.5) = 50 x 33, a uniform scale rounded to whole
    // pixels: the aspect stays 2 (the ratio 2 * (150/50) / (100/33) = 1.98 is rounding, not shape).
    {{"--flatten:res=33.3%:filter=gaussian"}, {"--resize:filter=gaussian", "33.3%"}, 50, 33, 2.0f},
    // Desqueeze to square pixels: 2 * (150/300) / (100/100) = 1; 300 x 100 on screen.
    {{"--flatten:res=300x100:filter=gaussian"},
     {"--resize:filter=gaussian", "300x100"},
     300,
     100,
     1.0f},
    {{"--flatten", "--resize:filter=catmull-rom", "300x100"},
     {"--resize:filter=catmull-rom", "300x100"},
     300,
     100,
     1.0f},
    // Wx0 keeps the shape: height int(64 * 100/150 + 0.5) = int(43.17) = 43, the scale
    // 64/150 rounded, so the aspect stays 2 (64 * 2 / 43 = 2.98 on screen: 3 but for the
    // rounding of 42.67 to 43 rows); 0xH: width int(40 * 150/100 + 0.5) = 60, exactly 3.
    {{"--flatten:res=64x0:filter=lanczos3"}, {"--resize:filter=lanczos3", "64x0"}, 64, 43, 2.0f},
    {{"--flatten:res=0x40"}, {"--resize", "0x40"}, 60, 40, 2.0f},
    // Another grid: 2 * (150/640) / (100/480) = 2 * 72000 / 64000 = 2.25.
    {{"--flatten", "--resize:filter=mitchell", "640x480"},
     {"--resize:filter=mitchell", "640x480"},
     640,
     480,
     2.25f},
    // Desqueezed, then halved: 150 x 50 of aspect 1 (from the plate: 2 * (150/150) / (100/50)).
    {{"--flatten:res=300x100", "--resize", "50%"},
     {"--resize", "300x100", "--resize", "50%"},
     150,
     50,
     1.0f},
};

} // namespace

TEST(FpctoolPixelAspect, ResamplingKeepsThePicturesShapeAndOiiotoolsPixels)
{
    const std::string dir = test_dir();
    const std::string plate = anamorphic_plate(dir);
    // One oiiotool run for every case (--dup ... -o ... --pop on the flattened plate).
    std::vector<std::string> oiiotool = {plate, "--flatten"};
    for (size_t k = 0; k < k_cases.size(); ++k) {
        oiiotool.push_back("--dup");
        oiiotool.insert(oiiotool.end(), k_cases[k].oiiotool.begin(), k_cases[k].oiiotool.end());
        oiiotool.insert(oiiotool.end(), {"-d", "float", "-o",
                                         dir + "/oiiotool" + std::to_string(k) + ".exr", "--pop"});
    }
    const RunResult reference = run_oiiotool(dir, oiiotool);
    ASSERT_EQ(reference.status, 0) << reference.err;
    for (size_t k = 0; k < k_cases.size(); ++k) {
        const Case& c = k_cases[k];
        const std::string want_path = dir + "/oiiotool" + std::to_string(k) + ".exr";
        SCOPED_TRACE(c.fpctool.front() + (c.fpctool.size() > 1 ? " " + c.fpctool.back() : ""));
        std::vector<std::string> args = {plate};
        args.insert(args.end(), c.fpctool.begin(), c.fpctool.end());
        args.insert(args.end(), {"-o", dir + "/r.exr", "-o", dir + "/r.tif"});
        const RunResult run = run_fpctool(dir, args);
        ASSERT_EQ(run.status, 0) << run.err;
        const fpc::FlatImage got = fpc::read_flat_exr(dir + "/r.exr");
        const fpc::FlatImage want = fpc::read_flat_exr(want_path);
        EXPECT_EQ(got.display_window().width(), c.width);
        EXPECT_EQ(got.display_window().height(), c.height);
        EXPECT_EQ(got.display_window(), want.display_window());
        EXPECT_EQ(got.data_window(), want.data_window());
        EXPECT_TRUE(fpc_test::flat_near(got, want, {1e-5, 1e-5}, {"R", "G", "B", "A"}));
        EXPECT_FLOAT_EQ(pixel_aspect(dir + "/r.exr"), c.aspect);
        EXPECT_FLOAT_EQ(pixel_aspect(dir + "/r.tif"), c.aspect); // TIFF X/YResolution
        // On screen the picture keeps the plate's shape of 3, up to half a pixel of rounding
        // on each side.
        const double shape = double(c.width) * double(c.aspect) / double(c.height);
        EXPECT_NEAR(shape, 3.0, 3.0 * (0.5 / c.width + 0.5 / c.height));
        // oiiotool 2.4.7 keeps the input's pixelAspectRatio on every resize: where the grid
        // changes shape (the desqueeze, 640x480) its output is stretched on screen.
        EXPECT_EQ(pixel_aspect(want_path), 2.0f);
    }
}

TEST(FpctoolPixelAspect, OutputsWithoutResamplingKeepTheInputsAspect)
{
    const std::string dir = test_dir();
    const std::string plate = anamorphic_plate(dir);
    const RunResult run = run_fpctool(dir, {plate, "-o", dir + "/deep.exr", "--flatten", "-o",
                                            dir + "/flat.exr", "-o", dir + "/flat.tif"});
    ASSERT_EQ(run.status, 0) << run.err;
    EXPECT_TRUE(fpc::read_exr_parts(dir + "/deep.exr").at(0).deep);
    for (const char* out : {"/deep.exr", "/flat.exr", "/flat.tif"})
        EXPECT_EQ(pixel_aspect(dir + out), 2.0f) << out;
    // oiiotool writes the same aspect to a TIFF of the flattened plate.
    ASSERT_EQ(run_oiiotool(dir, {plate, "--flatten", "-o", dir + "/oiiotool.tif"}).status, 0);
    EXPECT_EQ(pixel_aspect(dir + "/oiiotool.tif"), 2.0f);
}

TEST(FpctoolPixelAspect, MaskedFlattensResampleTheAspectToo)
{
    // OpenDCX masks take flatten_subpixel_masks' path; its :res= changes the grid the same way.
    const std::string dir = test_dir();
    std::vector<std::vector<fpc_test::MaskedSample>> pixels;
    for (int p = 0; p < 8; ++p)
        pixels.push_back({{0.2f, 0.3f, 0.4f, 0.5f, 1.0f, 0x00000000ffffffffull}});
    fpc::write_deep_exr(dir + "/masked.exr", fpc_test::masked_image(pixels, 4)); // 4 x 2
    ASSERT_EQ(run_oiiotool(dir, {dir + "/masked.exr", "--attrib", "PixelAspectRatio", "2.0", "-o",
                                 dir + "/plate.exr"})
                  .status,
              0);
    const RunResult run =
        run_fpctool(dir, {"-v", dir + "/plate.exr", "--flatten:res=8x2", "-o", dir + "/wide.exr"});
    ASSERT_EQ(run.status, 0) << run.err;
    EXPECT_NE((run.out + run.err).find("per subpixel"), std::string::npos) << run.out << run.err;
    ASSERT_EQ(run_fpctool(dir, {dir + "/plate.exr", "--flatten", "-o", dir + "/same.exr"}).status,
              0);
    EXPECT_EQ(pixel_aspect(dir + "/wide.exr"), 1.0f); // 2 * (4/8) / (2/2)
    EXPECT_EQ(pixel_aspect(dir + "/same.exr"), 2.0f);
}
