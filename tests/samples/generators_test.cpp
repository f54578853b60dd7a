// The sample programs (samples/), run as a user runs them: each writes a deep EXR and a beauty it
// composited itself in painter's order; fpc's flatten of the deep file must give the beauty.
// Stock tools (exrheader, oiiotool) must read the files.
#include "run_program.h"
#include "test_support.h"

#include <fpc/exec.h>
#include <fpc/exr_reader.h>
#include <fpc/exr_writer.h>
#include <fpc/filter.h>
#include <fpc/flatten.h>
#include <fpc/resample.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;

using fpc_test::read_text;
using fpc_test::run_program;
using fpc_test::RunResult;

std::string program(const std::string& name)
{
    return std::string(FPC_SAMPLES_DIR) + "/" + name;
}

/// The words of an option string (the cases below have no quoting).
std::vector<std::string> words(const std::string& text)
{
    std::istringstream in(text);
    std::vector<std::string> result;
    for (std::string word; in >> word;)
        result.push_back(word);
    return result;
}

/// Runs sample program `name` with `args`, in `dir`.
RunResult run_sample(const std::string& dir, const std::string& name,
                     const std::vector<std::string>& args)
{
    return run_program(dir, program(name), args);
}

/// One generator at a small size; `args` are its options besides -o and --beauty.
struct Case {
    const char* label;
    const char* program;
    const char* args;
    bool volumes; ///< whether the deep file has ZBack
};

const Case kCases[] = {
    {"sweep", "fpc-sweep", "--width 64 --height 48 --fragments 20000 --depth 12", false},
    {"sweep_deep", "fpc-sweep", "--width 64 --height 48 --fragments 20000 --depth 2000", false},
    {"particles_front", "fpc-particles", "--width 96 --height 80 --count 300", false},
    {"particles_side", "fpc-particles", "--width 96 --height 80 --count 300 --view side", false},
    {"particles_unsorted", "fpc-particles", "--width 64 --height 64 --count 200 --as-rendered",
     false},
    {"volume_points", "fpc-volume", "--width 48 --height 40 --voxels 32", false},
    {"volume_slabs", "fpc-volume", "--width 48 --height 40 --voxels 32 --samples slabs", true},
    {"volume_slabs_unsorted", "fpc-volume",
     "--width 40 --height 40 --voxels 24 --samples slabs --yaw 70 --pitch -30 --as-rendered", true},
    {"polygon", "fpc-polygon", "--width 96 --height 72 --greebles 40 --segments 8", false},
    {"polygon_unsorted", "fpc-polygon",
     "--width 80 --height 60 --greebles 20 --segments 6 --yaw 200 --as-rendered", false},
    {"reyes", "fpc-reyes", "--width 48 --height 32 --blades 400", false},
    {"reyes_unsorted", "fpc-reyes",
     "--width 40 --height 30 --blades 300 --supersample 3 --shading-rate 0.5 --as-rendered", false},
};

/// Every program, for the tests of the shared command line.
const char* const kPrograms[] = {"fpc-sweep", "fpc-particles", "fpc-volume", "fpc-polygon",
                                 "fpc-reyes"};

void PrintTo(const Case& c, std::ostream* os)
{
    *os << c.label;
}

std::string case_name(const ::testing::TestParamInfo<Case>& info)
{
    return info.param.label;
}

class Generator : public ::testing::TestWithParam<Case> {
protected:
    /// Runs the generator with `seed` into the test's scratch folder; returns the deep file.
    std::string generate(uint64_t seed, const std::string& tag = "a")
    {
        const Case& c = GetParam();
        m_dir = m_dir.empty() ? fpc_test::test_dir() : m_dir;
        const std::string deep = m_dir + "/" + tag + "_deep.exr";
        std::vector<std::string> args = words(c.args);
        args.insert(args.end(),
                    {"--seed", std::to_string(seed), "-o", deep, "--beauty", beauty(tag)});
        const RunResult r = run_sample(m_dir, c.program, args);
        EXPECT_EQ(r.status, 0) << r.err;
        return deep;
    }
    std::string beauty(const std::string& tag = "a") const
    {
        return m_dir + "/" + tag + "_beauty.exr";
    }

    std::string m_dir;
};

TEST_P(Generator, FlattenEqualsItsPaintersBeauty)
{
    const std::string deep_path = generate(7);
    const fpc::DeepImage deep = fpc::DeepExrReader(deep_path).read_all();
    ASSERT_GT(deep.sample_count(), 0u);
    const fpc::FlatImage painted = fpc::read_flat_exr(beauty());
    for (fpc::Schedule schedule : {fpc::Schedule::Pixel, fpc::Schedule::Fragment}) {
        SCOPED_TRACE(fpc::to_string(schedule));
        fpc::FlatImage flat = fpc::make_flat_image(deep);
        fpc::FlattenOptions options;
        options.schedule = schedule;
        fpc::flatten(flat, deep, options, fpc::Exec{fpc::Backend::Cpu, 0});
        EXPECT_TRUE(fpc_test::flat_near(flat, painted, {1e-5, 0.0}, {"R", "G", "B", "A", "Z"}));
    }
}

TEST_P(Generator, SamplesAreFrontToBackUnlessAsRendered)
{
    const std::string deep_path = generate(7);
    const bool as_rendered =
        std::string(GetParam().args).find("--as-rendered") != std::string::npos;
    fpc::DeepExrReader reader(deep_path);
    // The writer leaves deepImageState out for MESSY, which is what an absent one means.
    const fpc::DeepState state =
        reader.info().has_state ? reader.info().state : fpc::DeepState::Messy;
    EXPECT_EQ(state, as_rendered ? fpc::DeepState::Messy : fpc::DeepState::Tidy);
    const fpc::DeepImage deep = reader.read_all();
    const float* z = deep.floats(deep.find_channel("Z"));
    int64_t unsorted = 0;
    for (int64_t p = 0; p < deep.pixel_count(); ++p)
        for (uint64_t s = deep.offsets()[p] + 1; s < deep.offsets()[p + 1]; ++s)
            unsorted += z[s] <= z[s - 1];
    if (as_rendered)
        EXPECT_GT(unsorted, 0);
    else
        EXPECT_EQ(unsorted, 0);
}

TEST_P(Generator, StockToolsReadTheDeepFile)
{
    const std::string deep = generate(7);
    const Case& c = GetParam();

    const RunResult header = run_program(m_dir, "exrheader", {deep});
    ASSERT_EQ(header.status, 0) << header.err;
    EXPECT_NE(header.out.find("type (type string): \"deepscanline\""), std::string::npos)
        << header.out;
    EXPECT_NE(header.out.find("compression (type compression): zip, individual scanlines"),
              std::string::npos)
        << header.out;
    for (const char* name : {"R", "G", "B", "A", "Z"})
        EXPECT_NE(header.out.find(std::string("    ") + name + ", 32-bit floating-point"),
                  std::string::npos)
            << name << "\n"
            << header.out;
    EXPECT_EQ(header.out.find("ZBack, 32-bit") != std::string::npos, c.volumes) << header.out;

    const RunResult info = run_program(m_dir, "oiiotool", {"--info", "-v", deep});
    ASSERT_EQ(info.status, 0) << info.err;
    EXPECT_NE(info.out.find("deep float openexr"), std::string::npos) << info.out;
    EXPECT_NE(info.out.find(c.volumes ? "channel list: R, G, B, A, Z, ZBack"
                                      : "channel list: R, G, B, A, Z\n"),
              std::string::npos)
        << info.out;
    EXPECT_NE(info.out.find("compression: \"zips\""), std::string::npos) << info.out;
}

TEST_P(Generator, StockToolsReadTheBeauty)
{
    generate(7);
    const RunResult info = run_program(m_dir, "oiiotool", {"--info", "-v", beauty()});
    ASSERT_EQ(info.status, 0) << info.err;
    EXPECT_NE(info.out.find("channel list: R, G, B, A, Z"), std::string::npos) << info.out;
    EXPECT_NE(info.out.find(", float openexr"), std::string::npos) << info.out;
}

TEST_P(Generator, SameSeedSameFilesOtherSeedOtherFiles)
{
    const std::string a = generate(11, "a");
    const std::string b = generate(11, "b");
    const std::string c = generate(12, "c");
    EXPECT_EQ(read_text(a), read_text(b));
    EXPECT_EQ(read_text(beauty("a")), read_text(beauty("b")));
    EXPECT_NE(read_text(a), read_text(c));
    EXPECT_NE(read_text(beauty("a")), read_text(beauty("c")));
}

INSTANTIATE_TEST_SUITE_P(Samples, Generator, ::testing::ValuesIn(kCases), case_name);

/// Bad command lines: one line on stderr, exit status 1, no output file. "OUT" stands for a
/// path in the test's scratch folder.
class BadOptions : public ::testing::TestWithParam<const char*> {};

TEST_P(BadOptions, OneLineErrorAndNoFile)
{
    const std::string dir = fpc_test::test_dir();
    const std::string out = dir + "/out.exr";
    std::vector<std::string> args = words(GetParam());
    std::replace(args.begin(), args.end(), std::string("OUT"), out);
    for (const char* name : kPrograms) {
        SCOPED_TRACE(name);
        const RunResult r = run_sample(dir, name, args);
        EXPECT_EQ(r.status, 1) << r.err;
        EXPECT_EQ(r.out, "");
        ASSERT_FALSE(r.err.empty());
        EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << r.err;
        EXPECT_EQ(r.err.rfind(std::string(name) + ": ", 0), 0u) << r.err;
        EXPECT_FALSE(fs::exists(out));
    }
}

INSTANTIATE_TEST_SUITE_P(Samples, BadOptions,
                         ::testing::Values("--width 0 -o OUT", "--width 12x -o OUT",
                                           "--seed -1 -o OUT", "--frobnicate -o OUT", "--width",
                                           "--width 16", "--beauty -o OUT",
                                           "-o /nonexistent-folder/out.exr",
                                           "-o OUT --beauty /nonexistent-folder/beauty.exr",
                                           "--width 65536 --height 65536 -o OUT"));

TEST(Samples, HelpPrintsUsageAndSucceeds)
{
    const std::string dir = fpc_test::test_dir();
    for (const char* name : kPrograms) {
        const RunResult r = run_sample(dir, name, {"--help"});
        EXPECT_EQ(r.status, 0) << r.err;
        EXPECT_EQ(r.out.rfind(std::string("usage: ") + name, 0), 0u) << r.out;
        EXPECT_NE(r.out.find("--seed"), std::string::npos) << r.out;
    }
}

TEST(Samples, ReyesFilteredBeautyEqualsFpcsFilteredFlatten)
{
    // A 48 x 32 frame at 4 x 4 subpixels: the deep image is 192 x 128, and a box of one output
    // pixel at a quarter of the resolution takes the mean of each 4 x 4 block (the paper's
    // filter step), which is what the generator's --filtered-beauty holds.
    const std::string dir = fpc_test::test_dir();
    const std::string deep_path = dir + "/reyes.exr";
    const std::string filtered_path = dir + "/filtered.exr";
    const RunResult r =
        run_sample(dir, "fpc-reyes",
                   {"--width", "48", "--height", "32", "--blades", "400", "--supersample", "4",
                    "-o", deep_path, "--filtered-beauty", filtered_path});
    ASSERT_EQ(r.status, 0) << r.err;
    const fpc::DeepImage deep = fpc::DeepExrReader(deep_path).read_all();
    ASSERT_EQ(deep.data_window(), (fpc::Box2i{0, 0, 191, 127}));
    const fpc::FlatImage painted = fpc::read_flat_exr(filtered_path);
    ASSERT_EQ(painted.data_window(), (fpc::Box2i{0, 0, 47, 31}));
    for (fpc::Schedule schedule : {fpc::Schedule::Pixel, fpc::Schedule::Fragment}) {
        SCOPED_TRACE(fpc::to_string(schedule));
        fpc::ResampleOptions options;
        options.filter = fpc::make_filter("box", 1.0f);
        options.display_window = painted.display_window();
        fpc::FlattenOptions flatten_options;
        flatten_options.schedule = schedule;
        const fpc::FlatImage flat =
            fpc::flatten_filtered(deep, options, flatten_options, fpc::Exec{fpc::Backend::Cpu, 0});
        EXPECT_TRUE(fpc_test::flat_near(flat, painted, {1e-5, 0.0}, {"R", "G", "B", "A"}));
    }
}

#ifdef FPC_TABLE1_PATH
TEST(Table1, SmallRunPrintsEveryRowAndTheCommandsThatRebuildItsInputs)
{
    const std::string dir = fpc_test::test_dir();
    const RunResult r = run_program(dir, FPC_TABLE1_PATH, {"--size", "small", "--reps", "1"});
    ASSERT_EQ(r.status, 0) << r.err;
    for (const char* application : {"Particles ", "Volume ", "Reyes (grass) ", "Polygon "})
        EXPECT_NE(r.out.find(std::string("\n") + application), std::string::npos)
            << application << "\n"
            << r.out;
    if (!fpc::cuda_available()) {
        EXPECT_NE(r.out.find("GPU columns skipped"), std::string::npos) << r.out;
    }
    // The polygon row's fragment count is that of the file its printed command writes.
    const std::string row = r.out.substr(r.out.find("\nPolygon ") + 1);
    std::istringstream fields(row.substr(row.find(' ')));
    std::string fragments;
    fields >> fragments;
    const size_t at = r.out.find("  fpc-polygon ");
    ASSERT_NE(at, std::string::npos) << r.out;
    const std::string command = r.out.substr(at + 2, r.out.find('\n', at) - at - 2);
    std::vector<std::string> args = words(command.substr(0, command.find(" -o ")));
    args.erase(args.begin()); // the program's name
    args.insert(args.end(), {"-o", dir + "/polygon.exr"});
    const RunResult polygon = run_sample(dir, "fpc-polygon", args);
    ASSERT_EQ(polygon.status, 0) << polygon.err;
    const fpc::DeepImage deep = fpc::DeepExrReader(dir + "/polygon.exr").read_all();
    char expected[32];
    std::snprintf(expected, sizeof expected, "%.3fM", double(deep.sample_count()) / 1e6);
    EXPECT_EQ(fragments, expected) << r.out;
}

TEST(Table1, BadOptionIsOneLineAndExitOne)
{
    const std::string dir = fpc_test::test_dir();
    for (const char* args : {"--reps 0", "--rows particles,comets", "--size huge", "--frob"}) {
        const RunResult r = run_program(dir, FPC_TABLE1_PATH, words(args));
        EXPECT_EQ(r.status, 1) << args << ": " << r.err;
        EXPECT_EQ(r.out, "") << args;
        EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << args << ": " << r.err;
    }
}
#endif

TEST(Samples, SweepScattersExactlyItsFragmentsOverTheRegion)
{
    // 6000 fragments at depth 15 cover a centred region of 6000 / 15 = 400 pixels: 20 x 20 in
    // a 64 x 48 frame, columns 22..41 and rows 14..33.
    const std::string dir = fpc_test::test_dir();
    const std::string deep_path = dir + "/sweep.exr";
    const RunResult r =
        run_sample(dir, "fpc-sweep",
                   words("--width 64 --height 48 --fragments 6000 --depth 15 -o " + deep_path));
    ASSERT_EQ(r.status, 0) << r.err;
    const fpc::DeepImage deep = fpc::DeepExrReader(deep_path).read_all();
    EXPECT_EQ(deep.sample_count(), 6000u);
    for (int y = 0; y < 48; ++y)
        for (int x = 0; x < 64; ++x) {
            const bool inside = x >= 22 && x <= 41 && y >= 14 && y <= 33;
            if (!inside) {
                ASSERT_EQ(deep.samples_in_pixel(deep.pixel_index(x, y)), 0u) << x << ", " << y;
            }
        }
}

TEST(Samples, ParticlesHeadOnAreDeeperThanFromTheSide)
{
    // The paper's Figure 2: the same particles, deeper pixels when the jet is seen head-on.
    const std::string dir = fpc_test::test_dir();
    uint32_t deepest[2] = {0, 0};
    const char* views[2] = {"front", "side"};
    for (int v = 0; v < 2; ++v) {
        const std::string path = dir + "/" + views[v] + ".exr";
        const RunResult r =
            run_sample(dir, "fpc-particles",
                       {"--width", "128", "--height", "128", "--view", views[v], "-o", path});
        ASSERT_EQ(r.status, 0) << r.err;
        const fpc::DeepImage deep = fpc::DeepExrReader(path).read_all();
        for (int64_t p = 0; p < deep.pixel_count(); ++p)
            deepest[v] = std::max(deepest[v], deep.samples_in_pixel(p));
    }
    EXPECT_GT(deepest[0], 3 * deepest[1]) << "front " << deepest[0] << ", side " << deepest[1];
}

} // namespace
