// fpctool end to end: runs the built program (FPCTOOL_PATH) on the real files of tests/data/deep
// and on broken ones, and checks outputs, messages, exit statuses and that failed runs leave no
// file behind.
#include "cli_test_support.h"
#include "test_support.h"

#include <fpc/deep_image.h>
#include <fpc/error.h>
#include <fpc/exec.h>
#include <fpc/exr_reader.h>
#include <fpc/exr_writer.h>
#include <fpc/flat_image.h>

#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <initializer_list>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;
using namespace fpc_cli_test;

/// Pixels of a deep file holding two samples with equal Z and ZBack. fpc merges them (SPEC.md
/// section 3); oiiotool composites one over the other, so its references differ there.
std::vector<bool> coincident_pixels(const std::string& path)
{
    const fpc::DeepImage image = fpc::DeepExrReader(path).read_all();
    const int z = image.find_channel("Z");
    const int zback = image.find_channel("ZBack");
    std::vector<bool> mask(size_t(image.pixel_count()), false);
    std::vector<std::pair<float, float>> depths;
    for (int64_t p = 0; p < image.pixel_count(); ++p) {
        depths.clear();
        for (uint64_t s = image.offsets()[p]; s < image.offsets()[p + 1]; ++s) {
            const float front = image.floats(z)[s];
            depths.emplace_back(front, zback < 0 ? front : std::max(front, image.floats(zback)[s]));
        }
        std::sort(depths.begin(), depths.end());
        mask[size_t(p)] = std::adjacent_find(depths.begin(), depths.end()) != depths.end();
    }
    return mask;
}

/// Copies `got`'s values into `ref` at the masked pixels (same data window), so that a
/// comparison skips them.
void skip_pixels(fpc::FlatImage& ref, const fpc::FlatImage& got, const std::vector<bool>& mask)
{
    for (int c = 0; c < ref.channel_count(); ++c) {
        const int gc = got.find_channel(ref.channels()[c].name);
        if (gc < 0 || ref.channels()[c].type == fpc::PixelType::Uint)
            continue;
        for (size_t p = 0; p < mask.size(); ++p)
            if (mask[p])
                ref.floats(c)[p] = got.floats(gc)[p];
    }
}

// ---------------------------------------------------------------------------------------------
// Flatten to EXR: RGBA equals oiiotool's reference where oiiotool is right (SPEC.md section 8:
// sorted, non-overlapping, single alpha, no coincident samples).

struct OiiotoolCase {
    const char* name;
    int coincident; ///< pixels with coincident samples (tests/data/deep/deepstats.json)
};

/// Names the case in test listings (instead of its bytes).
void PrintTo(const OiiotoolCase& c, std::ostream* os)
{
    *os << c.name;
}

class FpctoolFlattenMatchesOiiotool : public ::testing::TestWithParam<OiiotoolCase> {};

TEST_P(FpctoolFlattenMatchesOiiotool, Rgba)
{
    const std::string dir = test_dir();
    const std::string name = GetParam().name;
    const std::string out = dir + "/" + name + ".flat.exr";
    const RunResult run = run_fpctool(dir, {deep(name + ".exr"), "--flatten", "-o", out});
    ASSERT_EQ(run.status, 0) << run.err;
    EXPECT_EQ(run.err, "");
    const fpc::FlatImage got = fpc::read_flat_exr(out);
    fpc::FlatImage ref = fpc::read_flat_exr(deep("ref/" + name + ".flat.exr"));
    ASSERT_EQ(got.data_window(), ref.data_window());
    EXPECT_EQ(got.display_window(), ref.display_window());
    const std::vector<bool> coincident = coincident_pixels(deep(name + ".exr"));
    EXPECT_EQ(std::count(coincident.begin(), coincident.end(), true), GetParam().coincident);
    skip_pixels(ref, got, coincident);
    EXPECT_TRUE(fpc_test::flat_near(got, ref, {1e-3, 0.0}, {"R", "G", "B", "A"}));
    EXPECT_EQ(listing(dir), std::set<std::string>{name + ".flat.exr"});
}

INSTANTIATE_TEST_SUITE_P(FpctoolRealFiles, FpctoolFlattenMatchesOiiotool,
                         ::testing::Values(OiiotoolCase{"Balls_LowResLeftView", 15},
                                           OiiotoolCase{"Trunks_LowResLeftView", 33},
                                           OiiotoolCase{"11.deep", 0},
                                           OiiotoolCase{"multivariate.deep", 0},
                                           OiiotoolCase{"deepalpha_tiled", 0},
                                           OiiotoolCase{"tinydeep", 0}),
                         [](const ::testing::TestParamInfo<OiiotoolCase>& param) {
                             std::string n = param.param.name;
                             std::replace(n.begin(), n.end(), '.', '_');
                             return n;
                         });

/// Files oiiotool gets wrong (volumes, overlaps, RA/GA/BA) still flatten to a readable image.
class FpctoolFlattenRuns : public ::testing::TestWithParam<const char*> {};

TEST_P(FpctoolFlattenRuns, WritesReadableExr)
{
    const std::string dir = test_dir();
    const std::string name = GetParam();
    const std::string out = dir + "/out.exr";
    const RunResult run = run_fpctool(dir, {"-i", deep(name + ".exr"), "--flatten", "-o", out});
    ASSERT_EQ(run.status, 0) << run.err;
    const fpc::FlatImage got = fpc::read_flat_exr(out);
    const std::vector<fpc::ExrPartInfo> parts = fpc::read_exr_parts(deep(name + ".exr"));
    EXPECT_EQ(got.data_window(), parts[0].data_window);
    EXPECT_GE(got.find_channel("A"), 0);
}

INSTANTIATE_TEST_SUITE_P(FpctoolRealFiles, FpctoolFlattenRuns,
                         ::testing::Values("representativeDeepImage", "input-crop.deep",
                                           "deepResampleRGBError", "Trunks_Stereo_multipart"),
                         [](const ::testing::TestParamInfo<const char*>& param) {
                             std::string n = param.param;
                             std::replace(n.begin(), n.end(), '.', '_');
                             std::replace(n.begin(), n.end(), '-', '_');
                             return n;
                         });

TEST(FpctoolFlatten, SelectsPartByNameAndIndex)
{
    const std::string dir = test_dir();
    const std::string input = deep("Trunks_Stereo_multipart.exr");
    ASSERT_EQ(
        run_fpctool(dir, {input, "--part", "rgba.right", "--flatten", "-o", dir + "/by_name.exr"})
            .status,
        0);
    ASSERT_EQ(
        run_fpctool(dir, {input, "--part", "1", "--flatten", "-o", dir + "/by_index.exr"}).status,
        0);
    const fpc::FlatImage by_name = fpc::read_flat_exr(dir + "/by_name.exr");
    const fpc::FlatImage by_index = fpc::read_flat_exr(dir + "/by_index.exr");
    EXPECT_EQ(by_name.data_window(), (fpc::Box2i{0, 266, 1882, 1079}));
    EXPECT_TRUE(fpc_test::flat_near(by_name, by_index, {}));
    expect_failure(
        run_fpctool(dir, {input, "--part", "rgba.middle", "--flatten", "-o", dir + "/none.exr"}), 1,
        {"rgba.middle"});
    expect_failure(run_fpctool(dir, {input, "--part", "7", "--flatten", "-o", dir + "/none.exr"}),
                   1, {"Trunks_Stereo_multipart.exr"});
    EXPECT_EQ(listing(dir), (std::set<std::string>{"by_index.exr", "by_name.exr"}));
}

TEST(FpctoolFlatten, KeepsMetadata)
{
    const std::string dir = test_dir();
    const std::string input = deep("Balls_LowResLeftView.exr");
    const std::string out = dir + "/balls.exr";
    ASSERT_EQ(run_fpctool(dir, {input, "--flatten", "-o", out}).status, 0);
    const fpc::ExrPartInfo in = fpc::read_exr_parts(input).at(0);
    const fpc::ExrPartInfo flat = fpc::read_exr_parts(out).at(0);
    EXPECT_FALSE(flat.deep);
    EXPECT_EQ(flat.display_window, (fpc::Box2i{0, 0, 1023, 575}));
    EXPECT_EQ(flat.data_window, (fpc::Box2i{131, 170, 894, 575}));
    const auto attributes = [](const fpc::ExrPartInfo& part) {
        std::vector<std::pair<std::string, std::string>> kept;
        for (const auto& a : part.header.describe())
            if (a.first == "pixelAspectRatio" || a.first == "screenWindowCenter" ||
                a.first == "screenWindowWidth" || a.first == "owner" || a.first == "view")
                kept.push_back(a);
        std::sort(kept.begin(), kept.end());
        return kept;
    };
    const auto kept = attributes(in);
    EXPECT_GE(kept.size(), 3u); // pixelAspectRatio and the screen window are required
    EXPECT_EQ(attributes(flat), kept);
}

TEST(FpctoolFlatten, WritesFloatByDefaultHalfOnRequestAndIdsAsUint)
{
    const std::string dir = test_dir();
    const std::string input = deep("11.deep.exr"); // half R, G, B, A, Z and UINT ids
    const auto types = [](const std::string& path) {
        std::map<std::string, fpc::PixelType> t;
        const std::vector<fpc::ExrPartInfo> parts = fpc::read_exr_parts(path);
        for (const fpc::Channel& c : parts.at(0).channels)
            t[c.name] = c.type;
        return t;
    };
    ASSERT_EQ(run_fpctool(dir, {input, "--flatten", "-o", dir + "/f.exr"}).status, 0);
    ASSERT_EQ(run_fpctool(dir, {input, "--flatten", "-d", "half", "-o", dir + "/h.exr"}).status, 0);
    const auto f = types(dir + "/f.exr"), h = types(dir + "/h.exr");
    EXPECT_EQ(f.at("R"), fpc::PixelType::Float);
    EXPECT_EQ(f.at("A"), fpc::PixelType::Float);
    EXPECT_EQ(f.at("Z"), fpc::PixelType::Float);
    EXPECT_EQ(f.at("id"), fpc::PixelType::Uint);
    EXPECT_EQ(h.at("R"), fpc::PixelType::Half);
    EXPECT_EQ(h.at("id"), fpc::PixelType::Uint);
    expect_failure(run_fpctool(dir, {input, "--flatten", "-d", "double", "-o", dir + "/x.exr"}), 2,
                   {"-d", "double"});
}

TEST(FpctoolFlatten, FlattensWithEveryBackendSetting)
{
    const std::string dir = test_dir();
    const std::string input = deep("multivariate.deep.exr");
    ASSERT_EQ(run_fpctool(dir, {input, "--flatten", "--backend", "cpu", "--threads", "1",
                                "--schedule", "pixel", "-o", dir + "/pixel.exr"})
                  .status,
              0);
    ASSERT_EQ(run_fpctool(dir, {input, "--flatten", "--backend", "auto", "--schedule", "fragment",
                                "-o", dir + "/fragment.exr"})
                  .status,
              0);
    // The outputs are half: schedules and backends that agree to float rounding may still round
    // to neighbouring halves, so the tolerance is one half ulp.
    const fpc_test::Tolerance one_half_ulp{1e-3, 2e-3};
    EXPECT_TRUE(fpc_test::flat_near(fpc::read_flat_exr(dir + "/fragment.exr"),
                                    fpc::read_flat_exr(dir + "/pixel.exr"), one_half_ulp));
    const RunResult cuda =
        run_fpctool(dir, {input, "--flatten", "--backend", "cuda", "-o", dir + "/cuda.exr"});
    if (fpc::cuda_available()) {
        ASSERT_EQ(cuda.status, 0) << cuda.err;
        EXPECT_TRUE(fpc_test::flat_near(fpc::read_flat_exr(dir + "/cuda.exr"),
                                        fpc::read_flat_exr(dir + "/pixel.exr"), one_half_ulp));
    } else {
        expect_failure(cuda, 1, {"cuda"});
        EXPECT_FALSE(fs::exists(dir + "/cuda.exr"));
    }
}

TEST(FpctoolFlatten, VerboseReportsTheRun)
{
    const std::string dir = test_dir();
    const RunResult run =
        run_fpctool(dir, {deep("Balls_LowResLeftView.exr"), "--flatten", "-v", "--backend", "cpu",
                          "-o", dir + "/b.exr", "-o", dir + "/b.png"});
    ASSERT_EQ(run.status, 0) << run.err;
    for (const char* fact : {"band", "backend cpu", "schedule auto", "ms", "R, G, B, A",
                             "dropped Z", "display window"})
        EXPECT_NE(run.out.find(fact), std::string::npos) << fact << " not in:\n" << run.out;
}

// ---------------------------------------------------------------------------------------------
// Flatten to other formats through OpenImageIO.

/// Reads an image written by fpctool through OpenImageIO, as float.
struct Read {
    OIIO::ImageSpec spec;
    std::vector<float> pixels;
};

Read read_with_oiio(const std::string& path)
{
    Read r;
    auto in = OIIO::ImageInput::open(path);
    EXPECT_TRUE(in) << OIIO::geterror();
    if (!in)
        return r;
    r.spec = in->spec();
    r.pixels.resize(size_t(r.spec.image_pixels()) * size_t(r.spec.nchannels));
    EXPECT_TRUE(in->read_image(0, 0, 0, r.spec.nchannels, OIIO::TypeDesc::FLOAT, r.pixels.data()));
    return r;
}

TEST(FpctoolConvert, PngHoldsTheDisplayWindowUnpremultiplied)
{
    const std::string dir = test_dir();
    const std::string out = dir + "/balls.png";
    const RunResult run =
        run_fpctool(dir, {deep("Balls_LowResLeftView.exr"), "--flatten", "-o", out});
    ASSERT_EQ(run.status, 0) << run.err;
    const Read png = read_with_oiio(out);
    ASSERT_EQ(png.spec.width, 1024);
    ASSERT_EQ(png.spec.height, 576);
    ASSERT_EQ(png.spec.nchannels, 4);
    EXPECT_EQ(png.spec.channelnames, (std::vector<std::string>{"R", "G", "B", "A"}));
    // OIIO hands PNG pixels back premultiplied; compare with the reference where it is exact
    // to 8 bits: alpha 0 outside the data window, and the reference's clamped colour elsewhere.
    const fpc::FlatImage ref = fpc::read_flat_exr(deep("ref/Balls_LowResLeftView.flat.exr"));
    const std::vector<bool> coincident = coincident_pixels(deep("Balls_LowResLeftView.exr"));
    int64_t checked = 0;
    for (int y = 0; y < 576; ++y) {
        for (int x = 0; x < 1024; ++x) {
            const float* p = &png.pixels[(size_t(y) * 1024 + size_t(x)) * 4];
            if (!ref.data_window().contains(x, y)) {
                ASSERT_EQ(p[3], 0.0f) << "pixel (" << x << ", " << y << ")";
                continue;
            }
            const int64_t i = ref.pixel_index(x, y);
            if (coincident[size_t(i)])
                continue; // oiiotool does not merge these (see coincident_pixels)
            const float a = ref.floats(ref.find_channel("A"))[i];
            ASSERT_NEAR(p[3], a, 1.0 / 255) << "pixel (" << x << ", " << y << ")";
            if (a < 1.0f)
                continue;
            const float r = std::clamp(ref.floats(ref.find_channel("R"))[i], 0.0f, 1.0f);
            ASSERT_NEAR(p[0], r, 1.0 / 255) << "pixel (" << x << ", " << y << ")";
            ++checked;
        }
    }
    EXPECT_GT(checked, 10000);
    EXPECT_EQ(listing(dir), std::set<std::string>{"balls.png"});
}

TEST(FpctoolConvert, TiffAndJpeg)
{
    const std::string dir = test_dir();
    const RunResult run = run_fpctool(
        dir, {deep("11.deep.exr"), "--flatten", "-o", dir + "/a.tif", "-o", dir + "/a.jpg"});
    ASSERT_EQ(run.status, 0) << run.err;
    const Read tif = read_with_oiio(dir + "/a.tif");
    EXPECT_EQ(tif.spec.nchannels, 4);
    EXPECT_EQ(tif.spec.width, 256);
    const Read jpg = read_with_oiio(dir + "/a.jpg");
    EXPECT_EQ(jpg.spec.nchannels, 3);
    EXPECT_EQ(jpg.spec.height, 256);
}

TEST(FpctoolConvert, AlphaOnlyImageBecomesGrey)
{
    const std::string dir = test_dir();
    const RunResult run =
        run_fpctool(dir, {deep("deepalpha_tiled.exr"), "--flatten", "-o", dir + "/alpha.png"});
    ASSERT_EQ(run.status, 0) << run.err;
    const Read png = read_with_oiio(dir + "/alpha.png");
    EXPECT_EQ(png.spec.nchannels, 1);
    EXPECT_EQ(png.spec.width, 160);
}

// ---------------------------------------------------------------------------------------------
// --info and --stats.

TEST(FpctoolInfo, DescribesScanlinePart)
{
    const std::string dir = test_dir();
    for (const auto& args :
         {std::vector<std::string>{"--info", deep("Balls_LowResLeftView.exr")},
          std::vector<std::string>{deep("Balls_LowResLeftView.exr"), "--info"}}) {
        const RunResult run = run_fpctool(dir, args);
        ASSERT_EQ(run.status, 0) << run.err;
        for (const char* fact :
             {"1 part", "\"rgba.left\"", "deepscanline", "764 x 406", "(131, 170) - (894, 575)",
              "(0, 0) - (1023, 575), 1024 x 576", "zips", "deepImageState", "absent",
              "premultiplied by \"A\"", "half", "float", "front visible depth"})
            EXPECT_NE(run.out.find(fact), std::string::npos) << fact << " not in:\n" << run.out;
    }
}

TEST(FpctoolInfo, DescribesTilesPartsStateAndAlphas)
{
    const std::string dir = test_dir();
    const RunResult tiled = run_fpctool(dir, {"--info", deep("deepalpha_tiled.exr")});
    ASSERT_EQ(tiled.status, 0) << tiled.err;
    EXPECT_NE(tiled.out.find("deeptile"), std::string::npos) << tiled.out;
    EXPECT_NE(tiled.out.find("64 x 64"), std::string::npos) << tiled.out;

    const RunResult parts = run_fpctool(dir, {"--info", deep("Trunks_Stereo_multipart.exr")});
    ASSERT_EQ(parts.status, 0) << parts.err;
    for (const char* fact : {"2 parts", "part 0 \"rgba.left\"", "part 1 \"rgba.right\""})
        EXPECT_NE(parts.out.find(fact), std::string::npos) << fact << " not in:\n" << parts.out;

    const RunResult state = run_fpctool(dir, {"--info", deep("11.deep.exr")});
    ASSERT_EQ(state.status, 0) << state.err;
    EXPECT_NE(state.out.find("deepImageState:"), std::string::npos) << state.out;
    EXPECT_EQ(state.out.find("absent"), std::string::npos) << state.out;
    EXPECT_NE(state.out.find("id, never blended"), std::string::npos) << state.out;

    // RenderMan-style RA/GA/BA are the alphas of R, G, B (SPEC.md section 1).
    const RunResult rman = run_fpctool(dir, {"--info", deep("input-crop.deep.exr")});
    ASSERT_EQ(rman.status, 0) << rman.err;
    EXPECT_NE(rman.out.find("premultiplied by \"RA\""), std::string::npos) << rman.out;
    EXPECT_NE(rman.out.find("back depth"), std::string::npos) << rman.out;

    const RunResult flat = run_fpctool(dir, {"--info", deep("ref/Balls_LowResLeftView.flat.exr")});
    ASSERT_EQ(flat.status, 0) << flat.err;
    EXPECT_NE(flat.out.find("scanlineimage"), std::string::npos) << flat.out;

    const RunResult verbose = run_fpctool(dir, {"--info", "-v", deep("Balls_LowResLeftView.exr")});
    ASSERT_EQ(verbose.status, 0) << verbose.err;
    EXPECT_NE(verbose.out.find("pixelAspectRatio"), std::string::npos) << verbose.out;
}

TEST(FpctoolStats, ReportsTheKeyFacts)
{
    const std::string dir = test_dir();
    const RunResult run = run_fpctool(dir, {deep("representativeDeepImage.exr"), "--stats"});
    ASSERT_EQ(run.status, 0) << run.err;
    for (const char* fact : {"191482", "227 at pixel (85, 20)", "1133", "sorted:", "yes, 0",
                             "yes, 159121", "yes, 161", "histogram", "128-255:"})
        EXPECT_NE(run.out.find(fact), std::string::npos) << fact << " not in:\n" << run.out;
}

TEST(FpctoolStats, CoversEveryDeepPartUnlessOneIsChosen)
{
    const std::string dir = test_dir();
    const std::string input = deep("Trunks_Stereo_multipart.exr");
    const RunResult all = run_fpctool(dir, {input, "--stats"});
    ASSERT_EQ(all.status, 0) << all.err;
    EXPECT_NE(all.out.find("172743"), std::string::npos) << all.out;
    EXPECT_NE(all.out.find("193453"), std::string::npos) << all.out;
    const RunResult right = run_fpctool(dir, {input, "--stats", "--part", "rgba.right"});
    ASSERT_EQ(right.status, 0) << right.err;
    EXPECT_EQ(right.out.find("172743"), std::string::npos) << right.out;
    EXPECT_NE(right.out.find("193453"), std::string::npos) << right.out;
}

TEST(FpctoolStats, InfoStatsAndFlattenInOneRun)
{
    const std::string dir = test_dir();
    const RunResult run = run_fpctool(
        dir, {deep("tinydeep.exr"), "--info", "--stats", "--flatten", "-o", dir + "/t.exr"});
    ASSERT_EQ(run.status, 0) << run.err;
    EXPECT_NE(run.out.find("deepscanline"), std::string::npos);
    EXPECT_NE(run.out.find("1 at pixel (2, 2)"), std::string::npos) << run.out;
    EXPECT_TRUE(fs::exists(dir + "/t.exr"));
}

// ---------------------------------------------------------------------------------------------
// Bad input: a one-line message naming the file and the problem, exit status 1, no crash, no
// hang, no output file, and an existing output file left as it was.

class FpctoolBadInput : public ::testing::Test {
protected:
    void SetUp() override
    {
        m_dir = test_dir();
        write_text(m_dir + "/keep.exr", "existing exr");
        write_text(m_dir + "/keep.png", "existing png");
    }

    /// Flattens `input` to a new file and over the existing ones; each run must fail with
    /// status 1 naming every `mentions`, and change nothing in the folder.
    void expect_rejected(const std::string& input, std::initializer_list<std::string> mentions)
    {
        const std::set<std::string> before = listing(m_dir);
        for (const char* out : {"new.exr", "new.png", "keep.exr", "keep.png"})
            expect_failure(run_fpctool(m_dir, {input, "--flatten", "-o", m_dir + "/" + out}), 1,
                           mentions);
        EXPECT_EQ(listing(m_dir), before);
        EXPECT_EQ(read_text(m_dir + "/keep.exr"), "existing exr");
        EXPECT_EQ(read_text(m_dir + "/keep.png"), "existing png");
    }

    /// A copy of a real file, cut or damaged by `edit`.
    template <class Edit> std::string damaged_copy(const std::string& name, Edit edit)
    {
        std::string bytes = read_text(deep("Balls_LowResLeftView.exr"));
        edit(bytes);
        const std::string path = m_dir + "/" + name;
        write_text(path, bytes);
        return path;
    }

    /// A 4 x 3 deep file with channels R, G, B, A, Z (float) and one bad value.
    std::string bad_values(const std::string& name, const char* channel, float value)
    {
        fpc::DeepImage image = small_deep_image();
        image.floats(image.find_channel(channel))[image.offsets()[image.pixel_index(2, 1)] + 1] =
            value;
        const std::string path = m_dir + "/" + name;
        fpc::write_deep_exr(path, image);
        return path;
    }

    std::string m_dir;
};

TEST_F(FpctoolBadInput, TruncatedFile)
{
    const std::string path =
        damaged_copy("truncated.exr", [](std::string& b) { b.resize(b.size() / 2); });
    expect_rejected(path, {"truncated.exr"});
}

TEST_F(FpctoolBadInput, CorruptChunk)
{
    const std::string path = damaged_copy("corrupt.exr", [](std::string& b) {
        std::fill(b.begin() + std::ptrdiff_t(b.size() / 2),
                  b.begin() + std::ptrdiff_t(b.size() / 2 + 4096), '\xff');
    });
    expect_rejected(path, {"corrupt.exr"});
}

TEST_F(FpctoolBadInput, ZeroByteFile)
{
    write_text(m_dir + "/empty.exr", "");
    expect_rejected(m_dir + "/empty.exr", {"empty.exr"});
}

TEST_F(FpctoolBadInput, NotAnExrFile)
{
    write_text(m_dir + "/text.exr", "this is not an image, just some text\n");
    expect_rejected(m_dir + "/text.exr", {"text.exr"});
}

TEST_F(FpctoolBadInput, FlatExr)
{
    expect_rejected(deep("ref/Balls_LowResLeftView.flat.exr"),
                    {"Balls_LowResLeftView.flat.exr", "deep"});
}

TEST_F(FpctoolBadInput, DeepFileWithoutAlpha)
{
    expect_rejected(deep("deep-nosamples.exr"), {"deep-nosamples.exr", "alpha"});
}

TEST_F(FpctoolBadInput, NanColour)
{
    expect_rejected(bad_values("nan.exr", "G", std::numeric_limits<float>::quiet_NaN()),
                    {"nan.exr", "pixel (2, 1) sample 1 channel \"G\"", "NaN"});
}

TEST_F(FpctoolBadInput, InfiniteColour)
{
    expect_rejected(bad_values("inf.exr", "R", std::numeric_limits<float>::infinity()),
                    {"inf.exr", "pixel (2, 1) sample 1 channel \"R\"", "inf"});
}

TEST_F(FpctoolBadInput, AlphaOutOfRange)
{
    expect_rejected(
        bad_values("alpha.exr", "A", 1.5f),
        {"alpha.exr", "pixel (2, 1) sample 1 channel \"A\": alpha 1.5 is outside [0, 1]"});
}

TEST_F(FpctoolBadInput, NegativeDepth)
{
    expect_rejected(bad_values("depth.exr", "Z", -3.0f),
                    {"depth.exr", "pixel (2, 1) sample 1 channel \"Z\"", "negative"});
}

TEST_F(FpctoolBadInput, MissingInput)
{
    expect_rejected(m_dir + "/absent.exr", {"absent.exr"});
    expect_failure(run_fpctool(m_dir, {"--info", m_dir + "/absent.exr"}), 1, {"absent.exr"});
    expect_failure(run_fpctool(m_dir, {"--stats", m_dir + "/absent.exr"}), 1, {"absent.exr"});
}

TEST_F(FpctoolBadInput, InfoAndStatsOfBrokenFiles)
{
    write_text(m_dir + "/empty.exr", "");
    const std::string truncated =
        damaged_copy("truncated.exr", [](std::string& b) { b.resize(b.size() / 2); });
    expect_failure(run_fpctool(m_dir, {"--info", m_dir + "/empty.exr"}), 1, {"empty.exr"});
    expect_failure(run_fpctool(m_dir, {"--stats", truncated}), 1, {"truncated.exr"});
    expect_failure(run_fpctool(m_dir, {"--stats", deep("ref/tinydeep.flat.exr")}), 1,
                   {"tinydeep.flat.exr", "deep"});
}

TEST_F(FpctoolBadInput, UnwritableOutput)
{
    const std::set<std::string> before = listing(m_dir);
    expect_failure(run_fpctool(m_dir, {deep("tinydeep.exr"), "--flatten", "-o",
                                       m_dir + "/no/such/folder/out.png"}),
                   1, {"out.png"});
    expect_failure(run_fpctool(m_dir, {deep("tinydeep.exr"), "--flatten", "-o",
                                       m_dir + "/no/such/folder/out.exr"}),
                   1, {"out.exr"});
    EXPECT_EQ(listing(m_dir), before);
}

// ---------------------------------------------------------------------------------------------
// Bad command lines: status 2.

TEST(FpctoolUsage, UnknownOptionGetsASuggestion)
{
    const std::string dir = test_dir();
    expect_failure(run_fpctool(dir, {deep("tinydeep.exr"), "--flaten", "-o", dir + "/x.exr"}), 2,
                   {"--flaten", "did you mean \"--flatten\""});
    expect_failure(run_fpctool(dir, {"--stat", deep("tinydeep.exr")}), 2, {"\"--stats\""});
    EXPECT_TRUE(listing(dir).empty());
}

TEST(FpctoolUsage, BadValues)
{
    const std::string dir = test_dir();
    const std::string input = deep("tinydeep.exr");
    expect_failure(run_fpctool(dir, {input, "--backend", "quantum", "--flatten"}), 2,
                   {"quantum", "cpu, cuda or auto"});
    expect_failure(run_fpctool(dir, {input, "--flatten", "--threads", "many"}), 2,
                   {"--threads", "many"});
    expect_failure(run_fpctool(dir, {input, "--flatten", "--schedule", "sometimes"}), 2,
                   {"sometimes"});
    expect_failure(run_fpctool(dir, {input, "--flatten", "--part"}), 2, {"--part"});
    expect_failure(run_fpctool(dir, {input, "--flatten", "-o", dir + "/x.nosuchformat"}), 2,
                   {"x.nosuchformat"});
    EXPECT_TRUE(listing(dir).empty());
}

TEST(FpctoolUsage, CommandsThatCannotRun)
{
    const std::string dir = test_dir();
    const std::string input = deep("tinydeep.exr");
    expect_failure(run_fpctool(dir, {}), 2, {"no input"});
    expect_failure(run_fpctool(dir, {input}), 2, {"nothing to do"});
    // A deep image can only go to EXR (as a deep file): a PNG needs --flatten before -o.
    expect_failure(run_fpctool(dir, {input, "-o", dir + "/x.png", "--flatten"}), 2,
                   {"x.png", "deep", "--flatten"});
    expect_failure(run_fpctool(dir, {"--flatten", input, "-o", dir + "/x.exr"}), 2,
                   {"--flatten", "needs an image"});
    expect_failure(run_fpctool(dir, {input, "--flatten", "--flatten", "-o", dir + "/x.exr"}), 2,
                   {"--flatten", "already flat"});
    EXPECT_TRUE(listing(dir).empty());
}

TEST(FpctoolUsage, NeverWritesOverItsInput)
{
    const std::string dir = test_dir();
    const std::string input = dir + "/in.exr";
    fs::copy_file(deep("tinydeep.exr"), input);
    const std::string bytes = read_text(input);
    expect_failure(run_fpctool(dir, {input, "--flatten", "-o", input}), 2, {"in.exr", "input"});
    expect_failure(run_fpctool(dir, {input, "--flatten", "-o", dir + "/./in.exr"}), 2,
                   {"in.exr", "input"});
    EXPECT_EQ(read_text(input), bytes);
    EXPECT_EQ(listing(dir), std::set<std::string>{"in.exr"});
}

TEST(FpctoolUsage, HelpAndVersion)
{
    const std::string dir = test_dir();
    const RunResult help = run_fpctool(dir, {"--help"});
    EXPECT_EQ(help.status, 0);
    for (const char* fact : {"--flatten", "--info", "--stats", "--part", "--backend", "--threads",
                             "-v", "png", "premultiplied", "dropped"})
        EXPECT_NE(help.out.find(fact), std::string::npos) << fact;
    const RunResult version = run_fpctool(dir, {"--version"});
    EXPECT_EQ(version.status, 0);
    EXPECT_EQ(version.out.rfind("fpctool " FPC_VERSION_STRING, 0), 0u) << version.out;
}

} // namespace
