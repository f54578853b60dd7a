// fpctool's oiiotool command model, end to end: the image stack, modifiers, -d, --ch, --crop,
// deep outputs, -q, the progress bar and frame sequences. Expected images come from oiiotool
// run on fpctool's plain flatten (which fpctool_test.cpp checks against oiiotool's references),
// or from the input file itself.
#include "cli_test_support.h"
#include "test_support.h"

#include <fpc/deep_image.h>
#include <fpc/exec.h>
#include <fpc/exr_reader.h>
#include <fpc/exr_writer.h>
#include <fpc/flat_image.h>
#include <fpc/flatten.h>

#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <limits>
#include <map>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;
using namespace fpc_cli_test;

RunResult run_oiiotool(const std::string& dir, const std::vector<std::string>& args)
{
    return run_program(dir, OIIOTOOL_PATH, args);
}

std::map<std::string, fpc::PixelType> channel_types(const std::string& path)
{
    std::map<std::string, fpc::PixelType> types;
    const std::vector<fpc::ExrPartInfo> parts = fpc::read_exr_parts(path);
    for (const fpc::Channel& c : parts.at(0).channels)
        types[c.name] = c.type;
    return types;
}

std::vector<std::string> channel_names(const fpc::FlatImage& image)
{
    std::vector<std::string> names;
    for (const fpc::Channel& c : image.channels())
        names.push_back(c.name);
    return names;
}

/// fpctool's plain flatten of `input`, the base the oiiotool expectations start from.
std::string plain_flatten(const std::string& dir, const std::string& input)
{
    const std::string out = dir + "/plain.exr";
    const RunResult run = run_fpctool(dir, {input, "--flatten", "-o", out});
    EXPECT_EQ(run.status, 0) << run.err;
    return out;
}

/// Runs oiiotool once on `in` with each of `cases` applied to a copy of it (--dup ARGS -o
/// --pop), and reads what each wrote: one start of oiiotool (about half a second) for all.
std::vector<fpc::FlatImage> oiiotool_results(const std::string& dir, const std::string& in,
                                             const std::vector<std::vector<std::string>>& cases)
{
    std::vector<std::string> all = {in};
    for (size_t k = 0; k < cases.size(); ++k) {
        all.push_back("--dup");
        all.insert(all.end(), cases[k].begin(), cases[k].end());
        all.insert(all.end(),
                   {"-d", "float", "-o", dir + "/oiiotool" + std::to_string(k) + ".exr", "--pop"});
    }
    const RunResult run = run_oiiotool(dir, all);
    EXPECT_EQ(run.status, 0) << run.err;
    std::vector<fpc::FlatImage> results;
    for (size_t k = 0; k < cases.size(); ++k)
        results.push_back(fpc::read_flat_exr(dir + "/oiiotool" + std::to_string(k) + ".exr"));
    return results;
}

// ---------------------------------------------------------------------------------------------
// The stack and the command line.

TEST(FpctoolStack, EveryInputIsDescribed)
{
    const std::string dir = test_dir();
    const RunResult run =
        run_fpctool(dir, {deep("tinydeep.exr"), deep("11.deep.exr"), "--info", "--stats"});
    ASSERT_EQ(run.status, 0) << run.err;
    const size_t tiny = run.out.find("tinydeep.exr\": 1 part");
    const size_t eleven = run.out.find("11.deep.exr\": 1 part");
    ASSERT_NE(tiny, std::string::npos) << run.out;
    ASSERT_NE(eleven, std::string::npos) << run.out;
    EXPECT_LT(tiny, eleven) << "inputs are described in command-line order";
    EXPECT_NE(run.out.find("1 at pixel (2, 2)"), std::string::npos) << run.out;
}

TEST(FpctoolStack, EachOutputWritesTheTopImage)
{
    // in -o deep.exr --flatten -o flat.exr: the first output is the deep input, the second its
    // flatten (oiiotool's order of evaluation).
    const std::string dir = test_dir();
    const std::string input = deep("multivariate.deep.exr");
    const RunResult run =
        run_fpctool(dir, {input, "-o", dir + "/deep.exr", "--flatten", "-o", dir + "/flat.exr"});
    ASSERT_EQ(run.status, 0) << run.err;
    const fpc::DeepImage in = fpc::DeepExrReader(input).read_all();
    const fpc::DeepImage copy = fpc::DeepExrReader(dir + "/deep.exr").read_all();
    ASSERT_EQ(copy.data_window(), in.data_window());
    ASSERT_EQ(copy.sample_count(), in.sample_count());
    ASSERT_TRUE(std::equal(in.offsets(), in.offsets() + in.pixel_count() + 1, copy.offsets()));
    for (int c = 0; c < in.channel_count(); ++c) {
        const int k = copy.find_channel(in.channels()[size_t(c)].name);
        ASSERT_GE(k, 0);
        EXPECT_EQ(copy.channels()[size_t(k)].type, in.channels()[size_t(c)].type);
        if (in.channels()[size_t(c)].type != fpc::PixelType::Uint) {
            EXPECT_TRUE(std::equal(in.floats(c), in.floats(c) + in.sample_count(), copy.floats(k)))
                << in.channels()[size_t(c)].name;
        }
    }
    EXPECT_FALSE(fpc::read_exr_parts(dir + "/flat.exr").at(0).deep);
    // Flattening the copy gives what flattening the input gave.
    ASSERT_EQ(run_fpctool(dir, {dir + "/deep.exr", "--flatten", "-o", dir + "/again.exr"}).status,
              0);
    EXPECT_TRUE(fpc_test::flat_near(fpc::read_flat_exr(dir + "/again.exr"),
                                    fpc::read_flat_exr(dir + "/flat.exr"), {}));
}

TEST(FpctoolStack, SingleDashSpellingsAreOiiotools)
{
    const std::string dir = test_dir();
    const RunResult run =
        run_fpctool(dir, {deep("tinydeep.exr"), "-flatten", "-o", dir + "/t.exr", "-info"});
    ASSERT_EQ(run.status, 0) << run.err;
    EXPECT_NE(run.out.find("deepscanline"), std::string::npos);
    EXPECT_TRUE(fs::exists(dir + "/t.exr"));
}

TEST(FpctoolStack, ModifiersAreCheckedWithSuggestions)
{
    const std::string dir = test_dir();
    const std::string input = deep("tinydeep.exr");
    expect_failure(run_fpctool(dir, {input, "--flatten", "-o:datatpe=half", dir + "/x.exr"}), 2,
                   {"-o", "unknown modifier \"datatpe\"", "did you mean \"datatype\""});
    expect_failure(run_fpctool(dir, {input, "--flatten", "-o:datatype", dir + "/x.exr"}), 2,
                   {"datatype", "key=value"});
    expect_failure(run_fpctool(dir, {input, "--flatten:zz=1", "-o", dir + "/x.exr"}), 2,
                   {"--flatten", "\"zz\""});
    expect_failure(run_fpctool(dir, {input, "--flatten", "-o:datatype=int7", dir + "/x.exr"}), 2,
                   {"int7", "uint16"});
    expect_failure(run_fpctool(dir, {input, "--flaten", "-o", dir + "/x.exr"}), 2,
                   {"unknown command \"--flaten\"", "did you mean \"--flatten\""});
    expect_failure(run_fpctool(dir, {input, "--crop", "10y10", "-o", dir + "/x.exr"}), 2,
                   {"--crop", "10y10", "WxH+X+Y"});
    expect_failure(run_fpctool(dir, {"--frames", "1-", input, "-o", dir + "/x.exr"}), 2,
                   {"--frames", "1-"});
    EXPECT_TRUE(listing(dir).empty());
}

TEST(FpctoolStack, QuietSilencesVerbose)
{
    const std::string dir = test_dir();
    const RunResult run =
        run_fpctool(dir, {deep("tinydeep.exr"), "-v", "-q", "--flatten", "-o", dir + "/t.exr"});
    ASSERT_EQ(run.status, 0) << run.err;
    EXPECT_EQ(run.out, "");
    EXPECT_EQ(run.err, "");
}

// ---------------------------------------------------------------------------------------------
// -d: the types oiiotool writes for the same arguments.

TEST(FpctoolDataTypes, PerChannelTypesMatchOiiotool)
{
    const std::string dir = test_dir();
    const std::string plain = plain_flatten(dir, deep("11.deep.exr"));
    ASSERT_EQ(run_fpctool(dir, {deep("11.deep.exr"), "--flatten", "-d", "half", "-d", "Z=float",
                                "-o", dir + "/fpctool.exr"})
                  .status,
              0);
    ASSERT_EQ(
        run_oiiotool(dir, {plain, "-d", "half", "-d", "Z=float", "-o", dir + "/oiio.exr"}).status,
        0);
    const auto got = channel_types(dir + "/fpctool.exr");
    const auto want = channel_types(dir + "/oiio.exr");
    for (const char* name : {"R", "G", "B", "A", "Z"})
        EXPECT_EQ(got.at(name), want.at(name)) << name;
    EXPECT_EQ(got.at("Z"), fpc::PixelType::Float);
    EXPECT_EQ(got.at("R"), fpc::PixelType::Half);
    EXPECT_EQ(got.at("id"), fpc::PixelType::Uint); // ids stay UINT under -d half
    // -o:datatype= is for that output only.
    ASSERT_EQ(run_fpctool(dir, {deep("11.deep.exr"), "--flatten", "-o:datatype=half",
                                dir + "/h.exr", "-o", dir + "/f.exr"})
                  .status,
              0);
    EXPECT_EQ(channel_types(dir + "/h.exr").at("G"), fpc::PixelType::Half);
    EXPECT_EQ(channel_types(dir + "/f.exr").at("G"), fpc::PixelType::Float);
}

TEST(FpctoolDataTypes, OtherFormatsGetTheirTypeFromOpenImageIO)
{
    const std::string dir = test_dir();
    ASSERT_EQ(run_fpctool(dir, {deep("11.deep.exr"), "--flatten", "-d", "uint16", "-o",
                                dir + "/a.png", "-o", dir + "/a.tif"})
                  .status,
              0);
    for (const char* name : {"a.png", "a.tif"}) {
        auto in = OIIO::ImageInput::open(dir + "/" + name);
        ASSERT_TRUE(in) << OIIO::geterror();
        EXPECT_EQ(in->spec().format, OIIO::TypeDesc::UINT16) << name;
    }
    expect_failure(
        run_fpctool(dir, {deep("11.deep.exr"), "--flatten", "-d", "uint8", "-o", dir + "/x.exr"}),
        2, {"uint8", "x.exr", "half or float"});
    EXPECT_FALSE(fs::exists(dir + "/x.exr"));
}

// ---------------------------------------------------------------------------------------------
// --ch and --crop, on deep and on flat images, against oiiotool on the plain flatten.

TEST(FpctoolChannels, SelectsReordersAndRenamesLikeOiiotool)
{
    const std::string dir = test_dir();
    const std::string input = deep("Balls_LowResLeftView.exr");
    const std::string plain = plain_flatten(dir, input);
    struct Case {
        std::string list;
        bool before_flatten; ///< on the deep image (alphas kept) or on the flat one
    };
    // On deep images Z stays: without depth every sample of a pixel sits at one depth, and the
    // composite changes.
    const std::vector<Case> cases = {{"R,G,B,A,Z", true}, {"A,R,Z", true},     {"B,G,R,A", false},
                                     {"A,Z", false},      {"red=R,A,Z", true}, {"3,0", false}};
    std::vector<std::vector<std::string>> oiiotool_cases;
    for (const Case& c : cases)
        oiiotool_cases.push_back({"--ch", c.list});
    const std::vector<fpc::FlatImage> wants = oiiotool_results(dir, plain, oiiotool_cases);
    for (size_t k = 0; k < cases.size(); ++k) {
        const Case& c = cases[k];
        SCOPED_TRACE(c.list);
        const std::string out = dir + "/ch.exr";
        const std::vector<std::string> args =
            c.before_flatten
                ? std::vector<std::string>{input, "--ch", c.list, "--flatten", "-o", out}
                : std::vector<std::string>{input, "--flatten", "--ch", c.list, "-o", out};
        const RunResult run = run_fpctool(dir, args);
        ASSERT_EQ(run.status, 0) << run.err;
        const fpc::FlatImage got = fpc::read_flat_exr(out);
        const fpc::FlatImage& want = wants[k];
        EXPECT_EQ(channel_names(got), channel_names(want));
        EXPECT_TRUE(fpc_test::flat_near(got, want, {1e-6, 1e-6}));
    }
    expect_failure(run_fpctool(dir, {input, "--ch", "R,Q", "--flatten", "-o", dir + "/x.exr"}), 1,
                   {"Balls_LowResLeftView.exr", "\"Q\""});
    expect_failure(run_fpctool(dir, {input, "--ch", "R,=0.5", "-o", dir + "/x.exr"}), 2,
                   {"--ch", "R,=0.5"});
    EXPECT_FALSE(fs::exists(dir + "/x.exr"));
}

TEST(FpctoolCrop, CropsAndPadsLikeOiiotool)
{
    const std::string dir = test_dir();
    const std::string input = deep("Balls_LowResLeftView.exr"); // data window 131,170 - 894,575
    const std::string plain = plain_flatten(dir, input);
    const std::vector<std::string> geometries = {"300x200+400+250", "100,100,999,599",
                                                 "64x64-10-20"};
    std::vector<std::vector<std::string>> oiiotool_cases;
    for (const std::string& geometry : geometries)
        oiiotool_cases.push_back({"--crop", geometry});
    const std::vector<fpc::FlatImage> wants = oiiotool_results(dir, plain, oiiotool_cases);
    for (size_t k = 0; k < geometries.size(); ++k) {
        const std::string& geometry = geometries[k];
        SCOPED_TRACE(geometry);
        for (bool before_flatten : {true, false}) {
            const std::string out = dir + "/crop.exr";
            const std::vector<std::string> args =
                before_flatten
                    ? std::vector<std::string>{input, "--crop", geometry, "--flatten", "-o", out}
                    : std::vector<std::string>{input, "--flatten", "--crop", geometry, "-o", out};
            const RunResult run = run_fpctool(dir, args);
            ASSERT_EQ(run.status, 0) << run.err;
            const fpc::FlatImage got = fpc::read_flat_exr(out);
            const fpc::FlatImage& want = wants[k];
            EXPECT_EQ(got.data_window(), want.data_window());
            EXPECT_EQ(got.display_window(), want.display_window());
            // oiiotool pads Z with 0; fpc's empty pixels have Z = +inf (flatten.h), so only
            // colour and alpha are compared.
            EXPECT_TRUE(fpc_test::flat_near(got, want, {1e-6, 1e-6}, {"R", "G", "B", "A"}));
        }
    }
}

TEST(FpctoolCrop, PadsDepthsWithInfinity)
{
    // Range mode writes Z and ZBack; pixels the crop adds outside the data window are empty:
    // depth +inf for both (flatten.h), colour and alpha 0.
    const std::string dir = test_dir();
    const std::string out = dir + "/crop.exr";
    const RunResult run =
        run_fpctool(dir, {deep("Balls_LowResLeftView.exr"), "--flatten:zmode=range", "--crop",
                          "64x64-10-20", "-o", out});
    ASSERT_EQ(run.status, 0) << run.err;
    const fpc::FlatImage got = fpc::read_flat_exr(out);
    const int64_t corner = got.pixel_index(-10, -20);
    for (const char* name : {"Z", "ZBack"}) {
        const int c = got.find_channel(name);
        ASSERT_GE(c, 0) << name;
        EXPECT_EQ(got.floats(c)[corner], std::numeric_limits<float>::infinity()) << name;
    }
    EXPECT_EQ(got.floats(got.find_channel("A"))[corner], 0.0f);
}

// ---------------------------------------------------------------------------------------------
// Progress: a bar on a terminal, nothing otherwise.

/// Whether every occurrence of `text` in `shown` (a terminal's output) starts a line: at the
/// start, after a newline, or after the bar was wiped off its line ("\r" and erase-line).
::testing::AssertionResult starts_lines(const std::string& shown, const std::string& text)
{
    int count = 0;
    for (size_t at = shown.find(text); at != std::string::npos; at = shown.find(text, at + 1)) {
        ++count;
        const std::string before = shown.substr(at >= 4 ? at - 4 : 0, std::min<size_t>(at, 4));
        const bool starts = at == 0 || shown[at - 1] == '\n' || before == "\r\033[K";
        if (!starts)
            return ::testing::AssertionFailure()
                   << "\"" << text << "\" at " << at << " follows \""
                   << shown.substr(at >= 40 ? at - 40 : 0, std::min<size_t>(at, 40)) << "\"";
    }
    if (count == 0)
        return ::testing::AssertionFailure() << "no \"" << text << "\" in " << shown;
    return ::testing::AssertionSuccess();
}

TEST(FpctoolProgress, TextOfALineIsPrintedAboveTheBar)
{
    // --stats and -v print while the bar is drawn: each of their lines goes above it.
    const std::string dir = test_dir();
    const std::string input = deep("Balls_LowResLeftView.exr");
    const RunResult run = run_fpctool_on_terminal(
        dir, {"-v", input, "--stats", "--tidy", "--flatten", "-o", dir + "/t.exr"});
    ASSERT_EQ(run.status, 0) << run.out;
    for (const std::string& line : {"\"" + input + "\" part 0", std::string("  pixels:"),
                                    "flatten \"" + input, std::string("write \"")})
        EXPECT_TRUE(starts_lines(run.out, line)) << line;
    EXPECT_NE(run.out.find("took"), std::string::npos) << run.out;
}

TEST(FpctoolProgress, BarOnATerminalOnly)
{
    const std::string dir = test_dir();
    const std::string input = deep("Trunks_LowResLeftView.exr");
    const RunResult terminal =
        run_fpctool_on_terminal(dir, {input, "--flatten", "-o", dir + "/t.exr"});
    ASSERT_EQ(terminal.status, 0) << terminal.out << terminal.err;
    for (const char* part : {"[", "100%", "rows/s", "took"})
        EXPECT_NE(terminal.out.find(part), std::string::npos) << part << " not in " << terminal.out;

    const RunResult quiet =
        run_fpctool_on_terminal(dir, {input, "-q", "--flatten", "-o", dir + "/q.exr"});
    ASSERT_EQ(quiet.status, 0) << quiet.out << quiet.err;
    EXPECT_EQ(quiet.out.find('%'), std::string::npos) << quiet.out;

    const RunResult pipe = run_fpctool(dir, {input, "--flatten", "-o", dir + "/p.exr"});
    ASSERT_EQ(pipe.status, 0) << pipe.err;
    EXPECT_EQ(pipe.err, "");
    EXPECT_EQ(pipe.out, "");
}

TEST(FpctoolProgress, InMemoryCommandsCountAsSteps)
{
    // Tidy, merge, holdout and resize report nothing while they run: the bar counts commands
    // and names the one at work as it starts.
    const std::string dir = test_dir();
    const std::string input = deep("Balls_LowResLeftView.exr");
    const std::vector<std::string> line = {input, "--tidy", "--flatten",   "--resize",
                                           "50%", "-o",     dir + "/t.exr"};
    const RunResult terminal = run_fpctool_on_terminal(dir, line);
    ASSERT_EQ(terminal.status, 0) << terminal.out << terminal.err;
    for (const char* part : {"  --tidy", "  --resize", "  -o", "25%", "100%", "commands/s", "took"})
        EXPECT_NE(terminal.out.find(part), std::string::npos) << part << " not in " << terminal.out;
    std::vector<std::string> quiet = line;
    quiet.insert(quiet.begin(), "-q");
    const RunResult silent = run_fpctool_on_terminal(dir, quiet);
    ASSERT_EQ(silent.status, 0) << silent.out << silent.err;
    EXPECT_EQ(silent.out.find('%'), std::string::npos) << silent.out;
    const RunResult pipe = run_fpctool(dir, line);
    ASSERT_EQ(pipe.status, 0) << pipe.err;
    EXPECT_EQ(pipe.err, "");
}

// ---------------------------------------------------------------------------------------------
// Frame sequences.

/// Copies deep test files to dir/NAME for each frame (frame -> source file).
void make_frames(const std::string& dir, const std::map<std::string, std::string>& frames)
{
    for (const auto& [name, source] : frames)
        fs::copy_file(deep(source), dir + "/" + name);
}

TEST(FpctoolSequence, NamesFramesAsOiiotoolDoes)
{
    // oiiotool writes the same wildcards; fpctool must read and write the same names.
    const std::string dir = test_dir();
    for (const std::string pattern : {"a.#.exr", "b.@@@.exr", "c.%03d.exr", "d.##.exr"}) {
        SCOPED_TRACE(pattern);
        const std::string oiio_dir = dir + "/oiio";
        const std::string fpc_dir = dir + "/fpc";
        fs::create_directories(oiio_dir);
        fs::create_directories(fpc_dir);
        ASSERT_EQ(run_oiiotool(dir, {"--frames", "7-9", "--create", "4x4", "3", "-o",
                                     oiio_dir + "/" + pattern})
                      .status,
                  0);
        const RunResult run = run_fpctool(dir, {"--frames", "7-9", deep("tinydeep.exr"),
                                                "--flatten", "-o", fpc_dir + "/" + pattern});
        ASSERT_EQ(run.status, 0) << run.err;
        EXPECT_EQ(listing(fpc_dir), listing(oiio_dir));
        EXPECT_EQ(listing(fpc_dir).size(), 3u);
        fs::remove_all(oiio_dir);
        fs::remove_all(fpc_dir);
    }
}

TEST(FpctoolSequence, EveryFrameIsFlattened)
{
    const std::string dir = test_dir();
    make_frames(dir, {{"shot.0001.exr", "tinydeep.exr"},
                      {"shot.0002.exr", "multivariate.deep.exr"},
                      {"shot.0003.exr", "11.deep.exr"}});
    // Frames from --frames, from a range in the name, and from the files on disk.
    const std::vector<std::vector<std::string>> runs = {
        {"--frames", "1-3", dir + "/shot.#.exr", "--flatten", "-o", dir + "/a.#.exr"},
        {dir + "/shot.1-3#.exr", "--flatten", "-o", dir + "/b.#.exr"},
        {dir + "/shot.%04d.exr", "--flatten", "-o", dir + "/c.%04d.exr"}};
    for (const auto& args : runs) {
        const RunResult run = run_fpctool(dir, args);
        ASSERT_EQ(run.status, 0) << run.err;
        EXPECT_EQ(run.err, "");
    }
    for (const char* frame : {"0001", "0002", "0003"}) {
        SCOPED_TRACE(frame);
        const std::string single = dir + "/single." + frame + ".exr";
        ASSERT_EQ(
            run_fpctool(dir, {dir + "/shot." + frame + ".exr", "--flatten", "-o", single}).status,
            0);
        for (const char* prefix : {"a", "b", "c"})
            EXPECT_TRUE(
                fpc_test::flat_near(fpc::read_flat_exr(dir + "/" + prefix + "." + frame + ".exr"),
                                    fpc::read_flat_exr(single), {}))
                << prefix;
    }
}

TEST(FpctoolSequence, AFailingFrameDoesNotStopTheOthers)
{
    const std::string dir = test_dir();
    make_frames(dir, {{"shot.1001.exr", "tinydeep.exr"}, {"shot.1003.exr", "11.deep.exr"}});
    write_text(dir + "/shot.1002.exr", "not an image");
    const RunResult run = run_fpctool(
        dir, {"--frames", "1001-1003", dir + "/shot.#.exr", "--flatten", "-o", dir + "/f.#.exr"});
    EXPECT_EQ(run.status, 1);
    EXPECT_TRUE(fs::exists(dir + "/f.1001.exr"));
    EXPECT_TRUE(fs::exists(dir + "/f.1003.exr"));
    EXPECT_FALSE(fs::exists(dir + "/f.1002.exr"));
    EXPECT_NE(run.err.find("fpctool: error: frame 1002: "), std::string::npos) << run.err;
    EXPECT_NE(run.err.find("shot.1002.exr"), std::string::npos) << run.err;
    EXPECT_NE(run.err.find("1 of 3 frames failed"), std::string::npos) << run.err;
    EXPECT_EQ(std::count(run.err.begin(), run.err.end(), '\n'), 2) << run.err;
    // A missing frame is reported the same way.
    const RunResult missing = run_fpctool(
        dir, {"--frames", "1003-1004", dir + "/shot.#.exr", "--flatten", "-o", dir + "/g.#.exr"});
    EXPECT_EQ(missing.status, 1);
    EXPECT_NE(missing.err.find("frame 1004"), std::string::npos) << missing.err;
    EXPECT_TRUE(fs::exists(dir + "/g.1003.exr"));
}

TEST(FpctoolSequence, FrameTextAndErrorsNeverLandInsideTheBar)
{
    // On a terminal the bar is redrawn in place while frames run in parallel; each frame's
    // lines (-v) and errors are printed on lines of their own, with the bar wiped first.
    const std::string dir = test_dir();
    make_frames(dir, {{"shot.0001.exr", "tinydeep.exr"},
                      {"shot.0002.exr", "multivariate.deep.exr"},
                      {"shot.0004.exr", "11.deep.exr"}});
    write_text(dir + "/shot.0003.exr", "not an image");
    const RunResult run = run_fpctool_on_terminal(
        dir, {"-v", "--frames", "1-4", dir + "/shot.#.exr", "--flatten", "-o", dir + "/f.#.exr"});
    EXPECT_EQ(run.status, 1) << run.out;
    // script(1) copies stdout and stderr of the terminal, in the order shown, to its stdout.
    EXPECT_TRUE(starts_lines(run.out, "flatten \""));
    EXPECT_TRUE(starts_lines(run.out, "fpctool: error: frame 3: "));
    EXPECT_TRUE(starts_lines(run.out, "fpctool: error: 1 of 4 frames failed"));
}

TEST(FpctoolSequence, BadSequences)
{
    const std::string dir = test_dir();
    expect_failure(run_fpctool(dir, {dir + "/none.#.exr", "--flatten", "-o", dir + "/f.#.exr"}), 1,
                   {"none.#.exr", "--frames"});
    expect_failure(run_fpctool(dir, {"--frames", "1-2", deep("tinydeep.exr"), "--flatten", "-o",
                                     dir + "/f.exr"}),
                   2, {"--frames", "wildcard"});
    expect_failure(run_fpctool(dir, {"--frames", "1-2", dir + "/s.#.exr", "--flatten", "-o",
                                     dir + "/s.#.exr"}),
                   2, {"s.#.exr", "input"});
    expect_failure(run_fpctool(dir, {dir + "/s.#.exr", "--flatten", "-o", dir + "/one.exr"}), 2,
                   {"one.exr", "wildcard", "every frame"});
    EXPECT_TRUE(listing(dir).empty());
}

} // namespace

// ---------------------------------------------------------------------------------------------
// --flatten's modifiers and --resize: the core's options reached through the command line.

namespace {

/// The core's flatten of `input` under `options`, the expectation for --flatten:zmode/policy.
fpc::FlatImage core_flatten(const std::string& input, const fpc::FlattenOptions& options)
{
    const fpc::DeepImage image = fpc::DeepExrReader(input).read_all();
    fpc::FlatImage flat = fpc::make_flat_image(image, options);
    fpc::flatten(flat, image, options, fpc::Exec{fpc::Backend::Cpu, 0});
    return flat;
}

} // namespace

TEST(FpctoolFlattenModifiers, ZModesAndPoliciesAreTheCores)
{
    const std::string dir = test_dir();
    const std::string input = deep("input-crop.deep.exr"); // volumes, RA/GA/BA
    struct Case {
        std::string modifiers;
        fpc::FlattenOptions options;
    };
    fpc::FlattenOptions opaque, range, front_r;
    opaque.z_mode = fpc::ZMode::Opaque;
    range.z_mode = fpc::ZMode::Range;
    front_r.channel_rules = {{"R", fpc::ChannelPolicy::Front}, {"G", fpc::ChannelPolicy::Max}};
    for (const Case& c : {Case{":zmode=opaque", opaque}, Case{":zmode=range", range},
                          Case{":policy=R=front,G=max", front_r}}) {
        SCOPED_TRACE(c.modifiers);
        const std::string out = dir + "/m.exr";
        const RunResult run = run_fpctool(dir, {input, "--flatten" + c.modifiers, "-o", out});
        ASSERT_EQ(run.status, 0) << run.err;
        const fpc::FlatImage want = core_flatten(input, c.options);
        const fpc::FlatImage got = fpc::read_flat_exr(out);
        EXPECT_EQ(channel_names(got), channel_names(want));
        EXPECT_TRUE(fpc_test::flat_near(got, want, {}));
    }
    expect_failure(run_fpctool(dir, {input, "--flatten:zmode=back", "-o", dir + "/x.exr"}), 2,
                   {"--flatten", "back", "opaque"});
    expect_failure(run_fpctool(dir, {input, "--flatten:policy=R=blend", "-o", dir + "/x.exr"}), 2,
                   {"--flatten", "blend"});
    expect_failure(run_fpctool(dir, {input, "--flatten:filter=nope", "-o", dir + "/x.exr"}), 2,
                   {"nope", "lanczos3"});
    expect_failure(run_fpctool(dir, {input, "--flatten:width=2", "-o", dir + "/x.exr"}), 2,
                   {"width", "filter"});
    EXPECT_FALSE(fs::exists(dir + "/x.exr"));
}

TEST(FpctoolFlattenModifiers, FilteredFlattenAndResizeMatchOiiotoolResize)
{
    const std::string dir = test_dir();
    const std::string input = deep("Balls_LowResLeftView.exr");
    const std::string plain = plain_flatten(dir, input);
    struct Case {
        std::vector<std::string> fpctool;  ///< commands after the input
        std::vector<std::string> oiiotool; ///< on the plain flatten
    };
    const std::vector<Case> cases = {
        {{"--flatten:res=50%"}, {"--resize", "50%"}},
        {{"--flatten:res=512x288:filter=gaussian"}, {"--resize:filter=gaussian", "512x288"}},
        {{"--flatten", "--resize", "200%"}, {"--resize", "200%"}},
        {{"--flatten", "--resize:filter=box", "341x192"}, {"--resize:filter=box", "341x192"}},
        // oiiotool leaves an image resized to its own size as it is, unfiltered.
        {{"--flatten", "--resize:filter=gaussian", "100%"}, {"--resize:filter=gaussian", "100%"}}};
    std::vector<std::vector<std::string>> oiiotool_cases;
    for (const Case& c : cases)
        oiiotool_cases.push_back(c.oiiotool);
    const std::vector<fpc::FlatImage> wants = oiiotool_results(dir, plain, oiiotool_cases);
    for (size_t k = 0; k < cases.size(); ++k) {
        const Case& c = cases[k];
        SCOPED_TRACE(c.fpctool.back());
        std::vector<std::string> args = {input};
        args.insert(args.end(), c.fpctool.begin(), c.fpctool.end());
        args.insert(args.end(), {"-o", dir + "/r.exr"});
        const RunResult run = run_fpctool(dir, args);
        ASSERT_EQ(run.status, 0) << run.err;
        const fpc::FlatImage got = fpc::read_flat_exr(dir + "/r.exr");
        const fpc::FlatImage& want = wants[k];
        EXPECT_EQ(got.display_window(), want.display_window());
        EXPECT_EQ(got.data_window(), want.data_window());
        EXPECT_TRUE(fpc_test::flat_near(got, want, {1e-5, 1e-5}, {"R", "G", "B", "A"}));
    }
    // A box of one pixel at the input resolution is the plain flatten.
    ASSERT_EQ(
        run_fpctool(dir, {input, "--flatten:filter=box:width=1", "-o", dir + "/b.exr"}).status, 0);
    EXPECT_TRUE(fpc_test::flat_near(fpc::read_flat_exr(dir + "/b.exr"), fpc::read_flat_exr(plain),
                                    {1e-6, 1e-6}, {"R", "G", "B", "A"}));
    expect_failure(run_fpctool(dir, {input, "--resize", "50%", "-o", dir + "/x.exr"}), 2,
                   {"--resize", "--flatten:res=50%"});
    expect_failure(run_fpctool(dir, {input, "--flatten", "--resize", "half", "-o", dir + "/x.exr"}),
                   2, {"--resize", "half"});
}
