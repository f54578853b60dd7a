// fpctool's OpenColorIO commands: the embedded config passes ociocheck; conversions of flat
// images equal oiiotool's --colorconvert / --ociodisplay with the same config; conversions of
// deep images equal oiiotool's on the flattened image, and deep outputs equal OCIO's CPU
// processor applied to each sample (premultiplied for a matrix, unpremultiplied otherwise).
#include "cli_test_support.h"
#include "test_support.h"

#include <fpc/deep_image.h>
#include <fpc/exr_reader.h>
#include <fpc/exr_writer.h>
#include <fpc/flat_image.h>
#include <fpc/flatten.h>
#include <fpc/flatten_reference.h>

#include <OpenColorIO/OpenColorIO.h>
#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

namespace {

namespace fs = std::filesystem;
namespace OCIO = OCIO_NAMESPACE;
using namespace fpc_cli_test;

const std::string k_config = FPCTOOL_OCIO_CONFIG;
const fpc_test::Tolerance k_float{1e-5, 1e-5};
/// The embedded config's look (it changes 29% of Balls_LowResLeftView's pixels by up to 0.023).
const char* const k_gamut_look = "ACES 1.3 Reference Gamut Compression";

RunResult run_oiiotool(const std::string& dir, const std::vector<std::string>& args)
{
    return run_program(dir, OIIOTOOL_PATH, args);
}

/// Runs fpctool on `input` with `commands` before -o, reads the result.
fpc::FlatImage fpctool_result(const std::string& dir, const std::string& input,
                              const std::vector<std::string>& commands)
{
    std::vector<std::string> args = {input};
    args.insert(args.end(), commands.begin(), commands.end());
    args.insert(args.end(), {"-o", dir + "/fpctool.exr"});
    const RunResult run = run_fpctool(dir, args);
    EXPECT_EQ(run.status, 0) << run.err;
    return fpc::read_flat_exr(dir + "/fpctool.exr");
}

/// Runs oiiotool, with fpctool's config, on fpctool's plain flatten of `input`.
fpc::FlatImage oiiotool_result(const std::string& dir, const std::string& input,
                               const std::vector<std::string>& commands)
{
    const std::string plain = dir + "/plain.exr";
    EXPECT_EQ(run_fpctool(dir, {input, "--flatten", "-o", plain}).status, 0);
    std::vector<std::string> args = {"--colorconfig", k_config, plain};
    args.insert(args.end(), commands.begin(), commands.end());
    args.insert(args.end(), {"-d", "float", "-o", dir + "/oiiotool.exr"});
    const RunResult run = run_oiiotool(dir, args);
    EXPECT_EQ(run.status, 0) << run.err;
    return fpc::read_flat_exr(dir + "/oiiotool.exr");
}

TEST(FpctoolColourConfig, EmbeddedConfigPassesOciocheck)
{
    const std::string dir = test_dir();
    const RunResult check = run_program(dir, "ociocheck", {"--iconfig", k_config});
    EXPECT_NE(check.out.find("passed"), std::string::npos) << check.out << check.err;
    EXPECT_EQ(check.out.find("ERROR"), std::string::npos) << check.out;
    EXPECT_EQ(check.out.find("WARNING"), std::string::npos) << check.out;
    // The embedded text is that file: the same conversion with and without --colorconfig.
    const std::string input = deep("Balls_LowResLeftView.exr");
    const std::vector<std::string> convert = {"--flatten", "--colorconvert", "ACEScg",
                                              "sRGB - Texture"};
    const fpc::FlatImage embedded = fpctool_result(dir, input, convert);
    std::vector<std::string> with_file = {"--colorconfig", k_config};
    with_file.insert(with_file.end(), convert.begin(), convert.end());
    EXPECT_TRUE(fpc_test::flat_near(fpctool_result(dir, input, with_file), embedded, {}));
}

struct Conversion {
    const char* name;
    std::vector<std::string> commands; ///< the same for fpctool and oiiotool
};

void PrintTo(const Conversion& c, std::ostream* os)
{
    *os << c.name;
}

class FpctoolColourMatchesOiiotool : public ::testing::TestWithParam<Conversion> {};

TEST_P(FpctoolColourMatchesOiiotool, OnTheFlatImageAndOnTheDeepImageBeforeFlatten)
{
    // One oiiotool reference (it starts in about half a second) for both orders.
    const std::string dir = test_dir();
    const std::string input = deep("Balls_LowResLeftView.exr");
    const fpc::FlatImage want = oiiotool_result(dir, input, GetParam().commands);
    std::vector<std::string> after = {"--flatten"};
    after.insert(after.end(), GetParam().commands.begin(), GetParam().commands.end());
    EXPECT_TRUE(
        fpc_test::flat_near(fpctool_result(dir, input, after), want, k_float, {"R", "G", "B", "A"}))
        << "on the flat image";
    std::vector<std::string> before = GetParam().commands;
    before.push_back("--flatten");
    EXPECT_TRUE(fpc_test::flat_near(fpctool_result(dir, input, before), want, k_float,
                                    {"R", "G", "B", "A"}))
        << "on the deep image before --flatten";
}

INSTANTIATE_TEST_SUITE_P(
    FpctoolColour, FpctoolColourMatchesOiiotool,
    ::testing::Values(
        Conversion{"matrix", {"--colorconvert", "ACEScg", "Linear Rec.709 (sRGB)"}},
        Conversion{"matrix_by_alias", {"--colorconvert", "lin_ap0", "lin_ap1"}},
        Conversion{"two_matrices",
                   {"--colorconvert", "ACEScg", "lin_rec709", "--colorconvert", "lin_rec709",
                    "ACES2065-1"}},
        Conversion{"matrix_then_curve",
                   {"--colorconvert", "ACEScg", "lin_rec709", "--colorconvert", "lin_rec709",
                    "sRGB - Texture"}},
        Conversion{"srgb_curve", {"--colorconvert", "ACEScg", "sRGB - Texture"}},
        Conversion{"log", {"--colorconvert", "ACES2065-1", "ACEScct"}},
        Conversion{"unpremult", {"--colorconvert:unpremult=1", "ACEScg", "sRGB - Texture"}},
        Conversion{"tocolorspace", {"--iscolorspace", "ACES2065-1", "--tocolorspace", "sRGB"}},
        // oiiotool 2.4 cannot start a look from an EXR's implied "Linear": name the space.
        Conversion{"look", {"--iscolorspace", "ACEScg", "--ociolook", k_gamut_look}},
        Conversion{"look_from_to", {"--ociolook:from=lin_rec709:to=ACEScg", k_gamut_look}},
        Conversion{"look_inverse",
                   {"--ociolook:inverse=1:from=ACES2065-1:to=ACEScg", k_gamut_look}},
        Conversion{"display_aces",
                   {"--ociodisplay:from=ACEScg", "sRGB - Display", "ACES 1.0 - SDR Video"}},
        Conversion{"display_from",
                   {"--ociodisplay:from=lin_rec709", "sRGB - Display", "Un-tone-mapped"}}),
    [](const ::testing::TestParamInfo<Conversion>& param) { return param.param.name; });

/// Each sample of `got` against OCIO's CPU processor `cpu` applied to the same
/// sample of `input`: on the premultiplied colour, or divided by alpha (0 < alpha < 1) first
/// and multiplied after (deep samples are always unpremultiplied for a non-matrix conversion:
/// a curve of premultiplied samples would not composite to the curve of the composite).
void expect_samples_processed(const std::string& input, const std::string& got,
                              const OCIO::ConstCPUProcessorRcPtr& cpu, bool unpremult)
{
    const fpc::DeepImage in = fpc::DeepExrReader(input).read_all();
    const fpc::DeepImage out = fpc::DeepExrReader(got).read_all();
    ASSERT_EQ(out.sample_count(), in.sample_count());
    const int a = in.find_channel("A");
    int mismatches = 0;
    for (uint64_t s = 0; s < in.sample_count(); ++s) {
        const float alpha = in.floats(a)[s];
        const bool divide = unpremult && alpha > 0 && alpha < 1;
        float rgb[3];
        for (int k = 0; k < 3; ++k) {
            const float c = in.floats(in.find_channel(std::string(1, "RGB"[k])))[s];
            rgb[k] = divide ? c / alpha : c;
        }
        cpu->applyRGB(rgb);
        for (int k = 0; k < 3; ++k) {
            const float want = divide ? rgb[k] * alpha : rgb[k];
            const float value = out.floats(out.find_channel(std::string(1, "RGB"[k])))[s];
            if (std::abs(value - want) > 1e-5f + 1e-5f * std::abs(want) && ++mismatches < 5)
                ADD_FAILURE() << "sample " << s << " channel "
                              << "RGB"[k] << ": " << value << " != " << want;
        }
    }
    EXPECT_EQ(mismatches, 0);
}

/// expect_samples_processed with OCIO's processor from colour space `from` to `to`.
void expect_samples_converted(const std::string& input, const std::string& got, const char* from,
                              const char* to, bool unpremult)
{
    const OCIO::ConstConfigRcPtr config = OCIO::Config::CreateFromFile(k_config.c_str());
    expect_samples_processed(input, got, config->getProcessor(from, to)->getDefaultCPUProcessor(),
                             unpremult);
}

TEST(FpctoolColourDeep, MatrixOnPremultipliedSamples)
{
    const std::string dir = test_dir();
    const std::string input = deep("Balls_LowResLeftView.exr");
    const RunResult run = run_fpctool(dir, {input, "--colorconvert", "ACEScg", "lin_rec709", "-d",
                                            "float", "-o", dir + "/deep.exr"});
    ASSERT_EQ(run.status, 0) << run.err;
    EXPECT_TRUE(fpc::read_exr_parts(dir + "/deep.exr").at(0).deep);
    expect_samples_converted(input, dir + "/deep.exr", "ACEScg", "Linear Rec.709 (sRGB)", false);
}

TEST(FpctoolColourDeep, MatrixRunsOnSamplesBeforeAMinOrMaxPolicy)
{
    // max/min of converted samples is not the matrix of max/min: with such a policy the matrix
    // must run on the samples. Expected: the deep conversion (checked against OCIO above),
    // written, then flattened with the policy.
    const std::string dir = test_dir();
    const std::string input = deep("Balls_LowResLeftView.exr");
    const char* policy = "--flatten:policy=R=max,G=min";
    ASSERT_EQ(run_fpctool(dir, {input, "--colorconvert", "ACEScg", "lin_rec709", "-d", "float",
                                "-o", dir + "/deep.exr"})
                  .status,
              0);
    ASSERT_EQ(run_fpctool(dir, {dir + "/deep.exr", policy, "-o", dir + "/want.exr"}).status, 0);
    const RunResult run = run_fpctool(
        dir, {input, "--colorconvert", "ACEScg", "lin_rec709", policy, "-o", dir + "/got.exr"});
    ASSERT_EQ(run.status, 0) << run.err;
    EXPECT_TRUE(fpc_test::flat_near(fpc::read_flat_exr(dir + "/got.exr"),
                                    fpc::read_flat_exr(dir + "/want.exr"), {1e-6, 1e-6}));
}

TEST(FpctoolColourDeep, MatrixRunsOnSamplesWhenRGBHaveAlphasOfTheirOwn)
{
    // R, G, B over AR, AG, AB composite with different alphas, so a matrix on the flat result is
    // not the flatten of the converted samples. Expected: OCIO's processor on each sample's
    // premultiplied R, G, B, then the reference flatten.
    const std::string dir = test_dir();
    const fpc::Box2i window{0, 0, 0, 0};
    fpc::DeepImage image(window, window,
                         fpc::make_channel_table({{"R", fpc::PixelType::Float},
                                                  {"G", fpc::PixelType::Float},
                                                  {"B", fpc::PixelType::Float},
                                                  {"AR", fpc::PixelType::Float},
                                                  {"AG", fpc::PixelType::Float},
                                                  {"AB", fpc::PixelType::Float},
                                                  {"Z", fpc::PixelType::Float}}));
    const uint32_t count = 2;
    image.set_sample_counts(&count);
    const float samples[2][7] = {{0.8f, 0.2f, 0.1f, 0.9f, 0.3f, 0.5f, 1.0f},
                                 {0.1f, 0.6f, 0.3f, 0.2f, 0.8f, 0.6f, 2.0f}};
    for (int s = 0; s < 2; ++s)
        for (int c = 0; c < 7; ++c)
            image.floats(c)[s] = samples[s][c];
    fpc::write_deep_exr(dir + "/per_channel_alpha.exr", image);

    const OCIO::ConstConfigRcPtr config = OCIO::Config::CreateFromFile(k_config.c_str());
    const OCIO::ConstCPUProcessorRcPtr cpu =
        config->getProcessor("ACEScg", "Linear Rec.709 (sRGB)")->getDefaultCPUProcessor();
    for (int s = 0; s < 2; ++s) {
        float rgb[3] = {samples[s][0], samples[s][1], samples[s][2]};
        cpu->applyRGB(rgb);
        for (int k = 0; k < 3; ++k)
            image.floats(k)[s] = rgb[k];
    }
    fpc::FlatImage want = fpc::make_flat_image(image, {});
    fpc::flatten_reference(want, image);

    const fpc::FlatImage got =
        fpctool_result(dir, dir + "/per_channel_alpha.exr",
                       {"--colorconvert", "ACEScg", "lin_rec709", "--flatten"});
    EXPECT_TRUE(fpc_test::flat_near(got, want, k_float, {"R", "G", "B", "AR", "AG", "AB"}));
}

TEST(FpctoolColourLooks, DisplayLooksRunBeforeTheView)
{
    // --ociodisplay:looks=L from space S is oiiotool's --ociolook:from=S:to=S L, then the
    // display (oiiotool 2.4 itself drops :looks= with OpenColorIO 2).
    const std::string dir = test_dir();
    const std::string input = deep("Balls_LowResLeftView.exr");
    const std::string display = "sRGB - Display", view = "Un-tone-mapped";
    const fpc::FlatImage got =
        fpctool_result(dir, input,
                       {"--flatten", std::string("--ociodisplay:from=ACEScg:looks=") + k_gamut_look,
                        display, view});
    EXPECT_TRUE(
        fpc_test::flat_near(got,
                            oiiotool_result(dir, input,
                                            {"--ociolook:from=ACEScg:to=ACEScg", k_gamut_look,
                                             "--ociodisplay:from=ACEScg", display, view}),
                            k_float, {"R", "G", "B", "A"}));
    // The look does change the image.
    EXPECT_FALSE(fpc_test::flat_near(
        got, oiiotool_result(dir, input, {"--ociodisplay:from=ACEScg", display, view}), k_float,
        {"R", "G", "B"}));
}

TEST(FpctoolColourLooks, LooksOnUnpremultipliedSamplesOfADeepOutput)
{
    const std::string dir = test_dir();
    const std::string input = deep("Balls_LowResLeftView.exr");
    const RunResult run = run_fpctool(dir, {input, "--ociolook:from=ACEScg", k_gamut_look, "-d",
                                            "float", "-o", dir + "/deep.exr"});
    ASSERT_EQ(run.status, 0) << run.err;
    const OCIO::ConstConfigRcPtr config = OCIO::Config::CreateFromFile(k_config.c_str());
    OCIO::LookTransformRcPtr look = OCIO::LookTransform::Create();
    look->setSrc("ACEScg");
    look->setDst("ACEScg");
    look->setLooks(k_gamut_look);
    expect_samples_processed(input, dir + "/deep.exr",
                             config->getProcessor(look)->getDefaultCPUProcessor(), true);
}

TEST(FpctoolColourLooks, UnknownLooksAreUsageErrors)
{
    const std::string dir = test_dir();
    const std::string input = deep("tinydeep.exr");
    expect_failure(run_fpctool(dir, {input, "--ociolook", "ACES 1.3 Reference Gamut Compresion",
                                     "--flatten", "-o", dir + "/x.exr"}),
                   2, {"--ociolook", "did you mean \"ACES 1.3 Reference Gamut Compression\""});
    expect_failure(run_fpctool(dir, {input, "--ociodisplay:looks=grade", "sRGB - Display", "Raw",
                                     "--flatten", "-o", dir + "/x.exr"}),
                   2, {"--ociodisplay:looks", "\"grade\""});
    expect_failure(run_fpctool(dir, {input, "--ociolook:inverse=yes", k_gamut_look, "--flatten",
                                     "-o", dir + "/x.exr"}),
                   2, {"inverse"});
    EXPECT_TRUE(listing(dir).empty());
}

TEST(FpctoolColourDeep, MatricesBeforeFlattenRunInItsFinish)
{
    // -v says where a waiting conversion ran: matrices (one or several, composed) in the
    // flatten's finish (the CPU's here, the GPU's with --backend cuda), curves on the flat
    // result, and matrices on the samples under a policy rule. The values are checked against
    // oiiotool above.
    const std::string dir = test_dir();
    const std::string input = deep("Balls_LowResLeftView.exr");
    const auto verbose = [&](std::vector<std::string> commands) {
        commands.insert(commands.begin(), {"-v", input});
        commands.insert(commands.end(), {"-o", dir + "/out.exr"});
        const RunResult run = run_fpctool(dir, commands);
        EXPECT_EQ(run.status, 0) << run.err;
        return run.out + run.err;
    };
    const std::string folded = "colour matrix in the finish";
    EXPECT_NE(verbose({"--colorconvert", "ACEScg", "lin_rec709", "--colorconvert", "lin_rec709",
                       "ACES2065-1", "--flatten"})
                  .find(folded),
              std::string::npos);
    EXPECT_EQ(verbose({"--colorconvert", "ACEScg", "sRGB - Texture", "--flatten"}).find(folded),
              std::string::npos);
    EXPECT_EQ(
        verbose({"--colorconvert", "ACEScg", "lin_rec709", "--flatten:policy=R=max"}).find(folded),
        std::string::npos);
}

TEST(FpctoolColourDeep, ConversionsBeforeFlattenEqualOcioconvertOnTheFlatImage)
{
    // ocioconvert converts R, G, B of an RGBA image as they are (no division by alpha), as
    // fpctool does by default: the matrix in the flatten's finish, the curve on the flat result.
    const std::string dir = test_dir();
    const std::string input = deep("Balls_LowResLeftView.exr");
    const std::string plain = dir + "/plain.exr";
    ASSERT_EQ(run_fpctool(dir, {input, "--flatten", "--ch", "R,G,B,A", "-o", plain}).status, 0);
    for (const char* to : {"Linear Rec.709 (sRGB)", "sRGB - Texture"}) {
        SCOPED_TRACE(to);
        const RunResult ocio = run_program(
            dir, "env",
            {"OCIO=" + k_config, "ocioconvert", plain, "ACEScg", dir + "/ocio.exr", to});
        ASSERT_EQ(ocio.status, 0) << ocio.out << ocio.err;
        EXPECT_TRUE(fpc_test::flat_near(
            fpctool_result(dir, input, {"--colorconvert", "ACEScg", to, "--flatten"}),
            fpc::read_flat_exr(dir + "/ocio.exr"), k_float, {"R", "G", "B", "A"}));
    }
}

TEST(FpctoolColourDeep, MatrixOnTheCudaBackendEqualsTheCpuAndOiiotool)
{
    // Under --backend cuda the matrix runs on the samples before the CUDA flatten (the CUDA
    // finish has no colour matrix); under --backend cpu in the CPU's finish. Both must give
    // oiiotool's conversion of the flat image. Skipped only where fpctool says the CUDA backend
    // cannot run here.
    const std::string dir = test_dir();
    const std::string input = deep("Balls_LowResLeftView.exr");
    const auto run_on = [&](const char* backend, const std::string& out) {
        return run_fpctool(dir, {"--backend", backend, input, "--colorconvert", "ACEScg",
                                 "lin_rec709", "--flatten", "-o", out});
    };
    const RunResult cuda = run_on("cuda", dir + "/cuda.exr");
    if (failed_for_no_cuda_device(cuda))
        GTEST_SKIP() << "no CUDA backend here: " << cuda.err;
    ASSERT_EQ(cuda.status, 0) << cuda.err;
    const RunResult cpu = run_on("cpu", dir + "/cpu.exr");
    ASSERT_EQ(cpu.status, 0) << cpu.err;
    const fpc::FlatImage got = fpc::read_flat_exr(dir + "/cuda.exr");
    EXPECT_TRUE(fpc_test::flat_near(got, fpc::read_flat_exr(dir + "/cpu.exr"), k_float,
                                    {"R", "G", "B", "A"}))
        << "the CPU";
    EXPECT_TRUE(fpc_test::flat_near(
        got, oiiotool_result(dir, input, {"--colorconvert", "ACEScg", "lin_rec709"}), k_float,
        {"R", "G", "B", "A"}))
        << "oiiotool";
}

TEST(FpctoolColourDeep, CurvesOnUnpremultipliedSamples)
{
    const std::string dir = test_dir();
    const std::string input = deep("Balls_LowResLeftView.exr");
    const RunResult run = run_fpctool(dir, {input, "--colorconvert", "ACEScg", "sRGB - Texture",
                                            "-d", "float", "-o", dir + "/deep.exr"});
    ASSERT_EQ(run.status, 0) << run.err;
    expect_samples_converted(input, dir + "/deep.exr", "ACEScg", "sRGB - Texture", true);
}

/// A config whose space "b" is twice "a" (R, G, B doubled, A kept), in dir; returns its path.
std::string write_doubling_config(const std::string& dir)
{
    const std::string config = dir + "/double.ocio";
    write_text(config, R"(ocio_profile_version: 2.1
roles:
  default: a
  scene_linear: a
displays:
  d:
    - !<View> {name: v, colorspace: b}
colorspaces:
  - !<ColorSpace>
    name: a
  - !<ColorSpace>
    name: b
    from_scene_reference: !<MatrixTransform> {matrix: [2, 0, 0, 0, 0, 2, 0, 0, 0, 0, 2, 0, 0, 0, 0, 1]}
)");
    return config;
}

TEST(FpctoolColourConfig, ColorconfigAndOcioEnvironment)
{
    const std::string dir = test_dir();
    const std::string config = write_doubling_config(dir);
    const std::string input = deep("multivariate.deep.exr");
    const fpc::FlatImage plain = fpctool_result(dir, input, {"--flatten"});
    fpc::FlatImage doubled = fpctool_result(dir, input, {"--flatten"});
    for (const char* name : {"R", "G", "B"}) {
        float* c = doubled.floats(doubled.find_channel(name));
        for (int64_t p = 0; p < doubled.pixel_count(); ++p)
            c[p] *= 2;
    }
    const fpc::FlatImage by_flag = fpctool_result(
        dir, input, {"--colorconfig", config, "--colorconvert", "a", "b", "--flatten"});
    EXPECT_TRUE(fpc_test::flat_near(by_flag, doubled, k_float, {"R", "G", "B", "A"}));
    const RunResult by_env = run_program(dir, "env",
                                         {"OCIO=" + config, FPCTOOL_PATH, input, "--flatten",
                                          "--colorconvert", "a", "b", "-o", dir + "/env.exr"});
    ASSERT_EQ(by_env.status, 0) << by_env.err;
    EXPECT_TRUE(
        fpc_test::flat_near(fpc::read_flat_exr(dir + "/env.exr"), doubled, k_float, {"R", "A"}));
    // The embedded config does not know "a".
    expect_failure(run_fpctool(dir, {input, "--colorconvert", "a", "b", "-o", dir + "/x.exr"}), 2,
                   {"--colorconvert", "\"a\"", "embedded"});
}

TEST(FpctoolColourLooks, DisplayLooksReplaceTheViewsLooks)
{
    // Space b is 3 times a; view "graded" shows b through its own look "double" (x2), view
    // "plain" shows b without looks. So from a: plain = 3x, graded = 6x, and graded with
    // looks=half (x0.5) in place of "double" = 1.5x, half of plain.
    const std::string dir = test_dir();
    const std::string config = dir + "/looks.ocio";
    write_text(config, R"(ocio_profile_version: 2.1
roles:
  default: a
  scene_linear: a
displays:
  d:
    - !<View> {name: graded, colorspace: b, looks: double}
    - !<View> {name: plain, colorspace: b}
looks:
  - !<Look>
    name: double
    process_space: a
    transform: !<MatrixTransform> {matrix: [2, 0, 0, 0, 0, 2, 0, 0, 0, 0, 2, 0, 0, 0, 0, 1]}
  - !<Look>
    name: half
    process_space: a
    transform: !<MatrixTransform> {matrix: [0.5, 0, 0, 0, 0, 0.5, 0, 0, 0, 0, 0.5, 0, 0, 0, 0, 1]}
colorspaces:
  - !<ColorSpace>
    name: a
  - !<ColorSpace>
    name: b
    from_scene_reference: !<MatrixTransform> {matrix: [3, 0, 0, 0, 0, 3, 0, 0, 0, 0, 3, 0, 0, 0, 0, 1]}
)");
    const std::string input = deep("multivariate.deep.exr");
    const auto scaled = [&](float factor) {
        fpc::FlatImage image = fpctool_result(dir, input, {"--flatten"});
        for (const char* name : {"R", "G", "B"}) {
            float* c = image.floats(image.find_channel(name));
            for (int64_t p = 0; p < image.pixel_count(); ++p)
                c[p] *= factor;
        }
        return image;
    };
    const auto display = [&](const std::string& command, const char* view) {
        return fpctool_result(dir, input,
                              {"--colorconfig", config, "--flatten", command, "d", view});
    };
    EXPECT_TRUE(fpc_test::flat_near(display("--ociodisplay:from=a", "plain"), scaled(3), k_float,
                                    {"R", "G", "B", "A"}));
    EXPECT_TRUE(fpc_test::flat_near(display("--ociodisplay:from=a", "graded"), scaled(6), k_float,
                                    {"R", "G", "B", "A"}));
    EXPECT_TRUE(fpc_test::flat_near(display("--ociodisplay:from=a:looks=half", "graded"),
                                    scaled(1.5f), k_float, {"R", "G", "B", "A"}));
}

TEST(FpctoolColourConfig, BadNamesGetSuggestions)
{
    const std::string dir = test_dir();
    const std::string input = deep("tinydeep.exr");
    expect_failure(run_fpctool(dir, {input, "--colorconvert", "ACEScgg", "sRGB", "--flatten", "-o",
                                     dir + "/x.exr"}),
                   2, {"ACEScgg", "did you mean \"ACEScg\""});
    expect_failure(run_fpctool(dir, {input, "--ociodisplay", "sRGB", "Raw", "--flatten", "-o",
                                     dir + "/x.exr"}),
                   2, {"display \"sRGB\"", "sRGB - Display"});
    expect_failure(run_fpctool(dir, {input, "--ociodisplay", "sRGB - Display", "Film", "--flatten",
                                     "-o", dir + "/x.exr"}),
                   2, {"\"Film\"", "ACES 1.0 - SDR Video"});
    expect_failure(run_fpctool(dir, {input, "--colorconvert:unpremult=2", "ACEScg", "sRGB",
                                     "--flatten", "-o", dir + "/x.exr"}),
                   2, {"unpremult"});
    expect_failure(run_fpctool(dir, {"--colorconfig", dir + "/none.ocio", input, "--tocolorspace",
                                     "sRGB", "--flatten", "-o", dir + "/x.exr"}),
                   2, {"none.ocio"});
    // tinydeep has no R, G, B.
    expect_failure(
        run_fpctool(dir, {input, "--flatten", "--tocolorspace", "sRGB", "-o", dir + "/x.exr"}), 1,
        {"tinydeep.exr", "\"R\""});
    EXPECT_TRUE(listing(dir).empty());
}

TEST(FpctoolColourConfig, InputColourSpaceFromChromaticities)
{
    // representativeDeepImage.exr carries Rec.709 chromaticities (and no oiio:ColorSpace):
    // --tocolorspace starts from Linear Rec.709, not from scene_linear (ACEScg).
    const std::string dir = test_dir();
    const std::string input = deep("representativeDeepImage.exr");
    EXPECT_TRUE(
        fpc_test::flat_near(fpctool_result(dir, input, {"--flatten", "--tocolorspace", "ACEScg"}),
                            oiiotool_result(dir, input, {"--colorconvert", "lin_rec709", "ACEScg"}),
                            k_float, {"R", "G", "B", "A"}));
    // --iscolorspace wins over the file.
    EXPECT_TRUE(fpc_test::flat_near(
        fpctool_result(dir, input,
                       {"--iscolorspace", "ACES2065-1", "--flatten", "--tocolorspace", "ACEScg"}),
        oiiotool_result(dir, input, {"--colorconvert", "ACES2065-1", "ACEScg"}), k_float,
        {"R", "G", "B", "A"}));
}

TEST(FpctoolColourConfig, OutputsRecordTheColourSpace)
{
    const std::string dir = test_dir();
    const RunResult run =
        run_fpctool(dir, {deep("Balls_LowResLeftView.exr"), "--flatten", "--colorconvert", "ACEScg",
                          "sRGB - Texture", "-o", dir + "/a.png"});
    ASSERT_EQ(run.status, 0) << run.err;
    auto in = OIIO::ImageInput::open(dir + "/a.png");
    ASSERT_TRUE(in) << OIIO::geterror();
    EXPECT_EQ(in->spec().get_string_attribute("oiio:ColorSpace"), "sRGB - Texture");
}

/// The chromaticities attribute of an EXR as OpenImageIO reads it, or empty.
std::vector<float> chromaticities(const std::string& path)
{
    auto in = OIIO::ImageInput::open(path);
    EXPECT_TRUE(in) << OIIO::geterror();
    const OIIO::ParamValue* attribute = in ? in->spec().find_attribute("chromaticities") : nullptr;
    if (!attribute)
        return {};
    const float* xy = static_cast<const float*>(attribute->data());
    return std::vector<float>(xy, xy + 8);
}

TEST(FpctoolColourConfig, ExrOutputsRecordTheColourSpaceAndItsChromaticities)
{
    // The input's chromaticities (Rec.709) describe its primaries; after a conversion to ACEScg
    // the output's are AP1's with the ACES white (published: R 0.713 0.293, G 0.165 0.830,
    // B 0.128 0.044, W 0.32168 0.33767), to ACES2065-1 AP0's (R 0.7347 0.2653, G 0 1,
    // B 0.0001 -0.077), to sRGB Rec.709's with D65 (R 0.64 0.33, G 0.3 0.6, B 0.15 0.06,
    // W 0.3127 0.329).
    const std::string dir = test_dir();
    const std::string input = deep("representativeDeepImage.exr");
    const std::vector<float> ap1 = {0.713f, 0.293f, 0.165f,   0.830f,
                                    0.128f, 0.044f, 0.32168f, 0.33767f};
    const std::vector<float> ap0 = {0.7347f, 0.2653f, 0.0f,     1.0f,
                                    0.0001f, -0.077f, 0.32168f, 0.33767f};
    const std::vector<float> rec709 = {0.64f, 0.33f, 0.30f, 0.60f, 0.15f, 0.06f, 0.3127f, 0.3290f};
    const struct {
        const char* to;
        const std::vector<float>& xy;
    } cases[] = {{"ACEScg", ap1}, {"ACES2065-1", ap0}, {"sRGB - Texture", rec709}};
    for (const auto& c : cases) {
        for (const bool flatten : {true, false}) {
            SCOPED_TRACE(std::string(c.to) + (flatten ? ", flat" : ", deep"));
            const std::string out = dir + (flatten ? "/flat.exr" : "/deep.exr");
            std::vector<std::string> args = {input, "--tocolorspace", c.to};
            if (flatten)
                args.push_back("--flatten");
            args.insert(args.end(), {"-o", out});
            const RunResult run = run_fpctool(dir, args);
            ASSERT_EQ(run.status, 0) << run.err;
            auto in = OIIO::ImageInput::open(out);
            ASSERT_TRUE(in) << OIIO::geterror();
            EXPECT_EQ(in->spec().get_string_attribute("oiio:ColorSpace"), c.to);
            EXPECT_EQ(chromaticities(out), c.xy);
        }
    }
}

TEST(FpctoolColourConfig, UnknownPrimariesDropTheInputsChromaticities)
{
    // A config of fpctool does not know: the input's Rec.709 chromaticities would lie.
    const std::string dir = test_dir();
    const std::string config = write_doubling_config(dir);
    const std::string input = deep("representativeDeepImage.exr");
    ASSERT_FALSE(chromaticities(input).empty());
    const RunResult run = run_fpctool(dir, {"--colorconfig", config, input, "--colorconvert", "a",
                                            "b", "--flatten", "-o", dir + "/flat.exr"});
    ASSERT_EQ(run.status, 0) << run.err;
    EXPECT_TRUE(chromaticities(dir + "/flat.exr").empty());
}

/// A config in dir whose conversions read context variables (default SHOT=s0, SEQ=q0): the
/// colour space "graded" is the 1D LUT file "$SHOT.spi1d", the look "shot_look" the LUT
/// "${SEQ}_${SHOT}.spi1d", the view d/shot shows "graded". The LUTs (luts/) scale [0, 1]
/// linearly: s0 and q0_s0 by 2, s2 by 0.5, q1_s2 by 0.25. Returns the config's path.
std::string write_context_config(const std::string& dir)
{
    fs::create_directories(dir + "/luts");
    const auto lut = [&](const std::string& name, const char* top) {
        write_text(dir + "/luts/" + name + ".spi1d",
                   std::string("Version 1\nFrom 0.0 1.0\nLength 2\nComponents 1\n{\n0.0\n") + top +
                       "\n}\n");
    };
    lut("s0", "2.0");
    lut("q0_s0", "2.0");
    lut("s2", "0.5");
    lut("q1_s2", "0.25");
    const std::string config = dir + "/context.ocio";
    write_text(config, R"(ocio_profile_version: 2.1
search_path: luts
environment: {SEQ: q0, SHOT: s0}
roles:
  default: a
  scene_linear: a
displays:
  d:
    - !<View> {name: shot, colorspace: graded}
looks:
  - !<Look>
    name: shot_look
    process_space: a
    transform: !<FileTransform> {src: "${SEQ}_${SHOT}.spi1d", interpolation: linear}
colorspaces:
  - !<ColorSpace>
    name: a
  - !<ColorSpace>
    name: graded
    from_scene_reference: !<FileTransform> {src: "$SHOT.spi1d", interpolation: linear}
)");
    return config;
}

/// The flat EXR at `path` with OpenColorIO's processor `processor` applied to R, G, B as they
/// are.
fpc::FlatImage processed(const std::string& path, const OCIO::ConstProcessorRcPtr& processor)
{
    fpc::FlatImage image = fpc::read_flat_exr(path);
    const OCIO::ConstCPUProcessorRcPtr cpu = processor->getDefaultCPUProcessor();
    float* rgb[3] = {image.floats(image.find_channel("R")), image.floats(image.find_channel("G")),
                     image.floats(image.find_channel("B"))};
    for (int64_t p = 0; p < image.pixel_count(); ++p) {
        float pixel[3] = {rgb[0][p], rgb[1][p], rgb[2][p]};
        cpu->applyRGB(pixel);
        for (int k = 0; k < 3; ++k)
            rgb[k][p] = pixel[k];
    }
    return image;
}

/// The config's context with `vars` set.
OCIO::ConstContextRcPtr context_with(const OCIO::ConstConfigRcPtr& config,
                                     const std::vector<std::pair<const char*, const char*>>& vars)
{
    OCIO::ContextRcPtr context = config->getCurrentContext()->createEditableCopy();
    for (const auto& [key, value] : vars)
        context->setStringVar(key, value);
    return context;
}

/// What the context tests share: their config, the deep input, its plain flatten (on disk and
/// in memory), and fpctool run on the input with commands after its --flatten.
struct ContextInputs {
    std::string dir = test_dir();
    std::string config_path = write_context_config(dir);
    std::string input = deep("multivariate.deep.exr");
    std::string plain = dir + "/plain.exr";
    fpc::FlatImage flat;
    OCIO::ConstConfigRcPtr config = OCIO::Config::CreateFromFile(config_path.c_str());

    void flatten_plain()
    {
        ASSERT_EQ(run_fpctool(dir, {input, "--flatten", "--ch", "R,G,B,A", "-o", plain}).status, 0);
        flat = fpc::read_flat_exr(plain);
    }

    fpc::FlatImage fpctool_with(const std::vector<std::string>& commands) const
    {
        std::vector<std::string> all = {"--colorconfig", config_path, "--flatten"};
        all.insert(all.end(), commands.begin(), commands.end());
        return fpctool_result(dir, input, all);
    }
};

TEST(FpctoolColourContext, KeyAndValueSetContextVariablesOfTheConversion)
{
    // The same flat pixels (multivariate's flatten: colours in [0, 0.9]) through fpctool with
    // :key=:value=, through OpenColorIO's processor with that context, through ocioconvert with
    // the variable in its environment (the config declares SHOT and SEQ), and through oiiotool.
    ContextInputs in;
    ASSERT_NO_FATAL_FAILURE(in.flatten_plain());
    const std::string &dir = in.dir, &config_path = in.config_path, &plain = in.plain;
    const fpc::FlatImage& flat = in.flat;
    const OCIO::ConstConfigRcPtr& config = in.config;
    const auto fpctool_with = [&](const std::vector<std::string>& commands) {
        return in.fpctool_with(commands);
    };
    const std::vector<std::string> rgba = {"R", "G", "B", "A"};

    const fpc::FlatImage converted =
        fpctool_with({"--colorconvert:key=SHOT:value=s2", "a", "graded"});
    const fpc::FlatImage want = processed(
        plain, config->getProcessor(context_with(config, {{"SHOT", "s2"}}), "a", "graded"));
    EXPECT_TRUE(fpc_test::flat_near(converted, want, k_float, rgba)) << "OCIO's processor";
    // The variable matters: without it the default s0 doubles.
    const fpc::FlatImage default_context = fpctool_with({"--colorconvert", "a", "graded"});
    EXPECT_TRUE(fpc_test::flat_near(
        default_context, processed(plain, config->getProcessor("a", "graded")), k_float, rgba));
    EXPECT_FALSE(fpc_test::flat_near(converted, flat, k_float, {"R"}));
    EXPECT_FALSE(fpc_test::flat_near(converted, default_context, k_float, {"R"}));

    const RunResult ocio = run_program(
        dir, "env",
        {"OCIO=" + config_path, "SHOT=s2", "ocioconvert", plain, "a", dir + "/ocio.exr", "graded"});
    ASSERT_EQ(ocio.status, 0) << ocio.out << ocio.err;
    EXPECT_TRUE(
        fpc_test::flat_near(converted, fpc::read_flat_exr(dir + "/ocio.exr"), k_float, rgba))
        << "ocioconvert";
    const RunResult oiiotool =
        run_oiiotool(dir, {"--colorconfig", config_path, plain, "--colorconvert:key=SHOT:value=s2",
                           "a", "graded", "-d", "float", "-o", dir + "/oiiotool.exr"});
    ASSERT_EQ(oiiotool.status, 0) << oiiotool.err;
    EXPECT_TRUE(
        fpc_test::flat_near(converted, fpc::read_flat_exr(dir + "/oiiotool.exr"), k_float, rgba))
        << "oiiotool";
    EXPECT_TRUE(fpc_test::flat_near(
        fpctool_with({"--iscolorspace", "a", "--tocolorspace:key=SHOT:value=s2", "graded"}), want,
        k_float, rgba))
        << "--tocolorspace";
}

TEST(FpctoolColourContext, SeveralKeysOnLooksAndDisplays)
{
    // Two variables, comma separated as oiiotool takes them: the look reads q1_s2 (x0.25).
    ContextInputs in;
    ASSERT_NO_FATAL_FAILURE(in.flatten_plain());
    const std::string &dir = in.dir, &config_path = in.config_path, &plain = in.plain;
    const fpc::FlatImage& flat = in.flat;
    const OCIO::ConstConfigRcPtr& config = in.config;
    const auto fpctool_with = [&](const std::vector<std::string>& commands) {
        return in.fpctool_with(commands);
    };
    const std::vector<std::string> rgba = {"R", "G", "B", "A"};

    OCIO::LookTransformRcPtr look = OCIO::LookTransform::Create();
    look->setSrc("a");
    look->setDst("a");
    look->setLooks("shot_look");
    const fpc::FlatImage looked =
        fpctool_with({"--ociolook:from=a:key=SEQ,SHOT:value=q1,s2", "shot_look"});
    EXPECT_TRUE(fpc_test::flat_near(
        looked,
        processed(plain, config->getProcessor(context_with(config, {{"SEQ", "q1"}, {"SHOT", "s2"}}),
                                              look, OCIO::TRANSFORM_DIR_FORWARD)),
        k_float, rgba))
        << "OCIO's processor";
    EXPECT_FALSE(fpc_test::flat_near(looked, flat, k_float, {"R"}));
    const RunResult oiiotool =
        run_oiiotool(dir, {"--colorconfig", config_path, plain,
                           "--ociolook:from=a:to=a:key=SEQ,SHOT:value=q1,s2", "shot_look", "-d",
                           "float", "-o", dir + "/oiiotool.exr"});
    ASSERT_EQ(oiiotool.status, 0) << oiiotool.err;
    EXPECT_TRUE(
        fpc_test::flat_near(looked, fpc::read_flat_exr(dir + "/oiiotool.exr"), k_float, rgba))
        << "oiiotool";

    // oiiotool 2.4.7 drops :key=:value= on --ociodisplay (its result is the default s0's), so
    // the display is checked against OpenColorIO's processor and ocioconvert --view only.
    OCIO::DisplayViewTransformRcPtr view = OCIO::DisplayViewTransform::Create();
    view->setSrc("a");
    view->setDisplay("d");
    view->setView("shot");
    const fpc::FlatImage displayed =
        fpctool_with({"--ociodisplay:from=a:key=SHOT:value=s2", "d", "shot"});
    EXPECT_TRUE(fpc_test::flat_near(
        displayed,
        processed(plain, config->getProcessor(context_with(config, {{"SHOT", "s2"}}), view,
                                              OCIO::TRANSFORM_DIR_FORWARD)),
        k_float, rgba))
        << "OCIO's processor";
    const RunResult ocio = run_program(dir, "env",
                                       {"OCIO=" + config_path, "SHOT=s2", "ocioconvert", "--view",
                                        plain, "a", dir + "/ocio.exr", "d", "shot"});
    ASSERT_EQ(ocio.status, 0) << ocio.out << ocio.err;
    EXPECT_TRUE(
        fpc_test::flat_near(displayed, fpc::read_flat_exr(dir + "/ocio.exr"), k_float, rgba))
        << "ocioconvert --view";
}

TEST(FpctoolColourContext, BadKeyValueListsAreUsageErrors)
{
    const std::string dir = test_dir();
    const std::string config = write_context_config(dir);
    const std::string input = deep("multivariate.deep.exr");
    const auto run = [&](const std::string& command) {
        return run_fpctool(dir, {"--colorconfig", config, input, "--flatten", command, "a",
                                 "graded", "-o", dir + "/x.exr"});
    };
    expect_failure(run("--colorconvert:key=SEQ,SHOT:value=q1"), 2,
                   {"--colorconvert:key=SEQ,SHOT:value=q1", "one value for each key"});
    expect_failure(run("--colorconvert:value=s2"), 2, {"one value for each key"});
    expect_failure(run("--colorconvert:key=,SHOT:value=q1,s2"), 2, {"key 1 has no name"});
    // A value naming no file: OpenColorIO's message, with the file it looked for.
    expect_failure(run("--colorconvert:key=SHOT:value=s9"), 1, {"--colorconvert", "s9.spi1d"});
    EXPECT_FALSE(fs::exists(dir + "/x.exr"));
}

TEST(FpctoolColourLooks, AlternativesTakeTheFirstOptionOpenColorIOCanApply)
{
    // OpenColorIO's "a|b": the first option whose looks exist and whose files are found
    // (LookTransform tries each; a missing file moves on, a missing look stops). "lost" reads
    // a LUT that is not there; "double" and "half" scale R, G, B by 2 and 0.5.
    const std::string dir = test_dir();
    fs::create_directories(dir + "/luts");
    const std::string config_path = dir + "/alternatives.ocio";
    write_text(config_path, R"(ocio_profile_version: 2.1
search_path: luts
roles:
  default: a
  scene_linear: a
displays:
  d:
    - !<View> {name: v, colorspace: a}
looks:
  - !<Look>
    name: double
    process_space: a
    transform: !<MatrixTransform> {matrix: [2, 0, 0, 0, 0, 2, 0, 0, 0, 0, 2, 0, 0, 0, 0, 1]}
  - !<Look>
    name: half
    process_space: a
    transform: !<MatrixTransform> {matrix: [0.5, 0, 0, 0, 0, 0.5, 0, 0, 0, 0, 0.5, 0, 0, 0, 0, 1]}
  - !<Look>
    name: lost
    process_space: a
    transform: !<FileTransform> {src: lost.spi1d}
colorspaces:
  - !<ColorSpace>
    name: a
)");
    const OCIO::ConstConfigRcPtr config = OCIO::Config::CreateFromFile(config_path.c_str());
    const std::string input = deep("multivariate.deep.exr");
    const std::string plain = dir + "/plain.exr";
    ASSERT_EQ(run_fpctool(dir, {input, "--flatten", "-o", plain}).status, 0);
    const std::vector<std::string> rgba = {"R", "G", "B", "A"};
    const struct {
        const char* looks;
        float scale; ///< by hand: the option that applies
    } cases[] = {{"half|nope", 0.5f},
                 {"lost|double", 2.0f},
                 {"lost, half|double", 2.0f},
                 {"lost|-half", 2.0f},
                 {"double|lost", 2.0f}};
    for (const auto& c : cases) {
        SCOPED_TRACE(c.looks);
        const fpc::FlatImage got = fpctool_result(
            dir, input, {"--colorconfig", config_path, "--flatten", "--ociolook:from=a", c.looks});
        OCIO::LookTransformRcPtr look = OCIO::LookTransform::Create();
        look->setSrc("a");
        look->setDst("a");
        look->setLooks(c.looks);
        EXPECT_TRUE(
            fpc_test::flat_near(got, processed(plain, config->getProcessor(look)), k_float, rgba))
            << "OCIO's LookTransform";
        fpc::FlatImage scaled = fpc::read_flat_exr(plain);
        for (const char* name : {"R", "G", "B"}) {
            float* v = scaled.floats(scaled.find_channel(name));
            for (int64_t p = 0; p < scaled.pixel_count(); ++p)
                v[p] *= c.scale;
        }
        EXPECT_TRUE(fpc_test::flat_near(got, scaled, k_float, rgba)) << "by hand";
    }
    // No option applies: an unknown look first (named, with the nearest known one), or only
    // missing files (OpenColorIO's message names the file).
    expect_failure(run_fpctool(dir, {"--colorconfig", config_path, input, "--ociolook:from=a",
                                     "hlf|double", "--flatten", "-o", dir + "/x.exr"}),
                   2, {"--ociolook", "\"hlf\"", "did you mean \"half\""});
    expect_failure(run_fpctool(dir, {"--colorconfig", config_path, input, "--ociolook:from=a",
                                     "lost", "--flatten", "-o", dir + "/x.exr"}),
                   2, {"--ociolook", "lost.spi1d"});
    EXPECT_FALSE(fs::exists(dir + "/x.exr"));
}

} // namespace
