// fpctool's deep commands (--deepmerge, --tidy): the binary's results against the core's
// deep_merge, tidy and flatten called here on the same files (the core's own tests check those
// against the reference and OpenImageIO), plus what must hold whatever the core does. Files
// with OpenDCX subpixel masks: --flatten against fpc's reference flatten of every subpixel,
// averaged as OpenDCX does; their errors name the file and part.
#include "cli_test_support.h"
#include "subpixel_samples.h"
#include "test_support.h"

#include <fpc/deep_image.h>
#include <fpc/deep_merge.h>
#include <fpc/exec.h>
#include <fpc/exr_reader.h>
#include <fpc/exr_writer.h>
#include <fpc/flat_image.h>
#include <fpc/flatten.h>
#include <fpc/holdout.h>
#include <fpc/subpixel_mask.h>
#include <fpc/tidy.h>
#include <fpc/validate.h>

#include <gtest/gtest.h>

#include <filesystem>
#include <limits>
#include <random>
#include <set>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;
using namespace fpc_cli_test;

const fpc::Exec k_cpu{fpc::Backend::Cpu, 0};

fpc::FlatImage flattened(const fpc::DeepImage& image)
{
    fpc::FlatImage flat = fpc::make_flat_image(image);
    fpc::flatten(flat, image, {}, k_cpu);
    return flat;
}

void expect_same_samples(const fpc::DeepImage& got, const fpc::DeepImage& want)
{
    ASSERT_EQ(got.data_window(), want.data_window());
    ASSERT_EQ(got.sample_count(), want.sample_count());
    ASSERT_TRUE(std::equal(want.offsets(), want.offsets() + want.pixel_count() + 1, got.offsets()));
    for (int c = 0; c < want.channel_count(); ++c) {
        const fpc::Channel& channel = want.channels()[size_t(c)];
        const int k = got.find_channel(channel.name);
        ASSERT_GE(k, 0) << channel.name;
        if (channel.type == fpc::PixelType::Uint)
            EXPECT_TRUE(
                std::equal(want.uints(c), want.uints(c) + want.sample_count(), got.uints(k)))
                << channel.name;
        else
            EXPECT_TRUE(
                std::equal(want.floats(c), want.floats(c) + want.sample_count(), got.floats(k)))
                << channel.name;
    }
}

TEST(FpctoolDeepMerge, TwoAndThreeInputs)
{
    const std::string dir = test_dir();
    const std::string a = deep("Balls_LowResLeftView.exr");
    const std::string b = deep("Trunks_LowResLeftView.exr");
    const std::string c = deep("representativeDeepImage.exr");
    const fpc::DeepImage ia = fpc::DeepExrReader(a).read_all();
    const fpc::DeepImage ib = fpc::DeepExrReader(b).read_all();
    const fpc::DeepImage ic = fpc::DeepExrReader(c).read_all();

    // Two inputs, as oiiotool's --deepmerge: a deep output holds every sample of both.
    ASSERT_EQ(run_fpctool(dir, {a, b, "--deepmerge", "-d", "float", "-o", dir + "/ab.exr"}).status,
              0);
    const fpc::DeepImage ab = fpc::DeepExrReader(dir + "/ab.exr").read_all();
    EXPECT_EQ(ab.sample_count(), ia.sample_count() + ib.sample_count());
    expect_same_samples(ab, fpc::deep_merge({&ia, &ib}, {}, k_cpu));

    // Three with :n=3, flattened.
    const RunResult three =
        run_fpctool(dir, {a, b, c, "--deepmerge:n=3", "--flatten", "-o", dir + "/abc.exr"});
    ASSERT_EQ(three.status, 0) << three.err;
    EXPECT_TRUE(fpc_test::flat_near(fpc::read_flat_exr(dir + "/abc.exr"),
                                    flattened(fpc::deep_merge({&ia, &ib, &ic}, {}, k_cpu)), {}));

    expect_failure(run_fpctool(dir, {a, "--deepmerge", "--flatten", "-o", dir + "/x.exr"}), 2,
                   {"--deepmerge", "2"});
    expect_failure(run_fpctool(dir, {a, b, "--flatten", "--deepmerge", "-o", dir + "/x.exr"}), 2,
                   {"--deepmerge", "deep"});
    expect_failure(run_fpctool(dir, {a, b, "--deepmerge:n=1", "-o", dir + "/x.exr"}), 2,
                   {"--deepmerge:n"});
    EXPECT_FALSE(fs::exists(dir + "/x.exr"));
}

TEST(FpctoolDeepHoldout, TopImageHoldsOutTheOneBelow)
{
    // oiiotool's order: IMAGE HOLDOUT --deepholdout.
    const std::string dir = test_dir();
    const std::string image = deep("Balls_LowResLeftView.exr");
    const std::string holdout = deep("Trunks_LowResLeftView.exr");
    const fpc::DeepImage want = fpc::deep_holdout(fpc::DeepExrReader(image).read_all(),
                                                  fpc::DeepExrReader(holdout).read_all(), k_cpu);
    ASSERT_EQ(
        run_fpctool(dir, {image, holdout, "--deepholdout", "-d", "float", "-o", dir + "/held.exr"})
            .status,
        0);
    expect_same_samples(fpc::DeepExrReader(dir + "/held.exr").read_all(), want);
    const RunResult flat =
        run_fpctool(dir, {image, holdout, "--holdout", "--flatten", "-o", dir + "/flat.exr"});
    ASSERT_EQ(flat.status, 0) << flat.err;
    EXPECT_TRUE(fpc_test::flat_near(fpc::read_flat_exr(dir + "/flat.exr"), flattened(want), {}));
    expect_failure(run_fpctool(dir, {image, "--deepholdout", "-o", dir + "/x.exr"}), 2,
                   {"--deepholdout", "2"});
}

TEST(FpctoolTidy, DeepOutputIsTidyAndFlattensTheSame)
{
    const std::string dir = test_dir();
    const std::string input = deep("input-crop.deep.exr"); // volumes and overlaps
    const RunResult run = run_fpctool(dir, {input, "--tidy", "-d", "float", "-o", dir + "/t.exr"});
    ASSERT_EQ(run.status, 0) << run.err;
    const fpc::ExrPartInfo info = fpc::read_exr_parts(dir + "/t.exr").at(0);
    EXPECT_TRUE(info.has_state);
    EXPECT_EQ(info.state, fpc::DeepState::Tidy);
    const fpc::DeepImage in = fpc::DeepExrReader(input).read_all();
    const fpc::DeepImage got = fpc::DeepExrReader(dir + "/t.exr").read_all();
    expect_same_samples(got, fpc::tidy(in, {}, k_cpu));
    // flatten(tidy(x)) == flatten(x) to float rounding.
    EXPECT_TRUE(fpc_test::flat_near(flattened(got), flattened(in), {1e-5, 1e-5}));
    expect_failure(run_fpctool(dir, {input, "--tidy:threshold=2", "-o", dir + "/x.exr"}), 2,
                   {"--tidy:threshold=2"});
}

/// A 4 x 3 deep file, two samples a pixel, with a NaN colour at pixel (2, 1) sample 1 and an
/// alpha of 1.5 at pixel (0, 0) sample 0.
fpc::DeepImage bad_image()
{
    fpc::DeepImage image = small_deep_image();
    image.floats(1)[image.offsets()[image.pixel_index(2, 1)] + 1] =
        std::numeric_limits<float>::quiet_NaN();
    image.floats(3)[0] = 1.5f;
    return image;
}

TEST(FpctoolInvalid, ClampAndDropRepairAsTheCoreDoes)
{
    const std::string dir = test_dir();
    const std::string path = dir + "/bad.exr";
    fpc::write_deep_exr(path, bad_image());
    for (const char* policy : {"clamp", "drop"}) {
        SCOPED_TRACE(policy);
        fpc::DeepImage repaired = fpc::DeepExrReader(path).read_all();
        fpc::apply_invalid_policy(repaired, fpc::parse_invalid_policy(policy), "bad.exr");
        const fpc::FlatImage want = flattened(repaired);
        // Streamed (--flatten on the file) and read whole (--crop first), both spellings.
        for (const auto& args :
             {std::vector<std::string>{path, "--invalid", policy, "--flatten", "-o",
                                       dir + "/out.exr"},
              std::vector<std::string>{"--invalid=" + std::string(policy), path, "--crop",
                                       "4x3+0+0", "--flatten", "-o", dir + "/out.exr"}}) {
            const RunResult run = run_fpctool(dir, args);
            ASSERT_EQ(run.status, 0) << run.err;
            EXPECT_TRUE(fpc_test::flat_near(fpc::read_flat_exr(dir + "/out.exr"), want, {}));
        }
    }
    expect_failure(run_fpctool(dir, {path, "--flatten", "-o", dir + "/x.exr"}), 1,
                   {"bad.exr", "pixel (0, 0) sample 0 channel \"A\""});
    expect_failure(run_fpctool(dir, {path, "--invalid", "fix", "--flatten", "-o", dir + "/x.exr"}),
                   2, {"fix", "clamp"});
    EXPECT_FALSE(fs::exists(dir + "/x.exr"));
}

TEST(FpctoolDeepBackend, TidyHoldoutAndMergeTakeTheBackendSetting)
{
    // --backend cpu and the default (auto, which keeps these on the CPU) write the samples the
    // core's CPU operations make here; --backend cuda runs where a device is usable (tidy and
    // holdout on the GPU, merge on the host: their flatten equals the CPU's to float rounding)
    // and is fpctool's one-line no-device error otherwise, before any output is written.
    const std::string dir = test_dir();
    const std::string a = deep("input-crop.deep.exr"); // volumes and overlaps
    const std::string b = deep("Balls_LowResLeftView.exr");
    const std::string c = deep("Trunks_LowResLeftView.exr");
    const fpc::DeepImage ia = fpc::DeepExrReader(a).read_all();
    const fpc::DeepImage ib = fpc::DeepExrReader(b).read_all();
    const fpc::DeepImage ic = fpc::DeepExrReader(c).read_all();
    const struct {
        const char* name;
        std::vector<std::string> commands;
        fpc::DeepImage want;
    } lines[] = {
        {"tidy", {a, "--tidy"}, fpc::tidy(ia, {}, k_cpu)},
        {"holdout", {b, c, "--deepholdout"}, fpc::deep_holdout(ib, ic, k_cpu)},
        {"merge", {b, c, "--deepmerge"}, fpc::deep_merge({&ib, &ic}, {}, k_cpu)},
    };
    for (const auto& line : lines) {
        SCOPED_TRACE(line.name);
        const auto run_on = [&](const std::vector<std::string>& backend, const std::string& out) {
            std::vector<std::string> args = backend;
            args.insert(args.end(), line.commands.begin(), line.commands.end());
            args.insert(args.end(), {"-d", "float", "-o", out});
            return run_fpctool(dir, args);
        };
        for (const auto& backend : std::vector<std::vector<std::string>>{
                 {}, {"--backend", "cpu"}, {"--backend", "auto"}}) {
            const std::string out = dir + "/out.exr";
            const RunResult run = run_on(backend, out);
            ASSERT_EQ(run.status, 0) << run.err;
            expect_same_samples(fpc::DeepExrReader(out).read_all(), line.want);
            fs::remove(out);
        }
        const std::string out = dir + "/cuda.exr";
        const RunResult cuda = run_on({"--backend", "cuda"}, out);
        if (fpc::cuda_available()) {
            ASSERT_EQ(cuda.status, 0) << cuda.err;
            EXPECT_TRUE(fpc_test::flat_near(flattened(fpc::DeepExrReader(out).read_all()),
                                            flattened(line.want), {1e-5, 1e-5}));
            fs::remove(out);
        } else {
            EXPECT_TRUE(failed_for_no_cuda_device(cuda)) << cuda.status << ": " << cuda.err;
            EXPECT_FALSE(fs::exists(out));
        }
    }
}

/// A 6 x 4 image with random masks: legacy (0), full, sparse and dense ones, 0 to 4 samples a
/// pixel.
fpc::DeepImage random_masked_image()
{
    std::mt19937_64 rng(11);
    std::uniform_real_distribution<float> unit(0.0f, 1.0f);
    std::vector<std::vector<fpc_test::MaskedSample>> pixels(24);
    for (auto& p : pixels) {
        const int n = int(rng() % 5);
        for (int k = 0; k < n; ++k) {
            const float a = unit(rng) < 0.2f ? 1.0f : unit(rng);
            const uint64_t r = rng();
            const uint64_t mask = unit(rng) < 0.2f ? 0 : unit(rng) < 0.3f ? r & rng() : r;
            p.push_back({a * unit(rng), a * unit(rng), a * unit(rng), a, 10.0f * unit(rng), mask});
        }
    }
    return fpc_test::masked_image(pixels, 6);
}

TEST(FpctoolSubpixelMasks, FlattenCompositesEverySubpixel)
{
    const std::string dir = test_dir();
    const fpc::DeepImage image = random_masked_image();
    fpc::write_deep_exr(dir + "/masked.exr", image);
    const RunResult run =
        run_fpctool(dir, {"-v", dir + "/masked.exr", "--flatten", "-o", dir + "/flat.exr"});
    ASSERT_EQ(run.status, 0) << run.err;
    EXPECT_NE((run.out + run.err).find("per subpixel"), std::string::npos) << run.out << run.err;
    const fpc::FlatImage got = fpc::read_flat_exr(dir + "/flat.exr");
    EXPECT_LT(got.find_channel("deepabuf.sp1"), 0);
    EXPECT_TRUE(fpc_test::flat_near(got, fpc_test::flatten_reference_per_subpixel(image),
                                    {2e-6, 1e-6}, {"R", "G", "B", "A"}));
}

TEST(FpctoolSubpixelMasks, InfoNamesTheMaskAndFlagChannels)
{
    const std::string dir = test_dir();
    fpc::write_deep_exr(dir + "/masked.exr", random_masked_image());
    const RunResult run = run_fpctool(dir, {"--info", dir + "/masked.exr"});
    ASSERT_EQ(run.status, 0) << run.err;
    const auto line_of = [&](const std::string& channel) {
        const size_t at = run.out.find(" " + channel + " ");
        EXPECT_NE(at, std::string::npos) << channel << " in " << run.out;
        return at == std::string::npos ? std::string()
                                       : run.out.substr(at, run.out.find('\n', at) - at);
    };
    for (const char* mask : {"deepabuf.sp1", "deepabuf.sp2"}) {
        const std::string line = line_of(mask);
        EXPECT_NE(line.find("OpenDCX subpixel coverage mask bits (not composited)"),
                  std::string::npos)
            << line;
        EXPECT_EQ(line.find("premultiplied"), std::string::npos) << line;
    }
    EXPECT_NE(line_of("deepmeta.flags").find("OpenDCX sample flags"), std::string::npos);
    EXPECT_NE(line_of("R").find("premultiplied by \"A\""), std::string::npos);
}

TEST(FpctoolSubpixelMasks, ResolutionModifierFiltersTheSubpixels)
{
    // :res=50% with the default box: each output pixel is the mean of the 4 x 64 subpixels of
    // its 2 x 2 input pixels, that is the mean of their per-subpixel references.
    const std::string dir = test_dir();
    const fpc::DeepImage image = random_masked_image();
    fpc::write_deep_exr(dir + "/masked.exr", image);
    const RunResult run =
        run_fpctool(dir, {dir + "/masked.exr", "--flatten:res=50%", "-o", dir + "/half.exr"});
    ASSERT_EQ(run.status, 0) << run.err;
    const fpc::FlatImage full = fpc_test::flatten_reference_per_subpixel(image);
    fpc::FlatImage want(fpc::Box2i{0, 0, 2, 1}, fpc::Box2i{0, 0, 2, 1}, full.channels());
    for (int c = 0; c < 4; ++c)
        for (int y = 0; y < 2; ++y)
            for (int x = 0; x < 3; ++x) {
                float sum = 0.0f;
                for (int dy = 0; dy < 2; ++dy)
                    for (int dx = 0; dx < 2; ++dx)
                        sum += full.floats(c)[full.pixel_index(2 * x + dx, 2 * y + dy)];
                want.floats(c)[want.pixel_index(x, y)] = sum / 4.0f;
            }
    EXPECT_TRUE(fpc_test::flat_near(fpc::read_flat_exr(dir + "/half.exr"), want, {2e-6, 1e-6},
                                    {"R", "G", "B", "A"}));
}

/// A 2 x 1 image with channels `specs`: 1 and 2 samples, every value 0.25 but Z (1, 2) and
/// UINT channels (0); OpenDCX mask channels hold 0 (legacy samples: the whole pixel).
fpc::DeepImage masked_with_channels(const std::vector<fpc::ChannelSpec>& specs)
{
    const fpc::Box2i window{0, 0, 1, 0};
    fpc::DeepImage image(window, window, fpc::make_channel_table(specs));
    const uint32_t counts[] = {1, 2};
    image.set_sample_counts(counts);
    for (int c = 0; c < image.channel_count(); ++c) {
        const fpc::Channel& channel = image.channels()[size_t(c)];
        for (uint64_t s = 0; s < image.sample_count(); ++s) {
            if (channel.type == fpc::PixelType::Uint)
                image.uints(c)[s] = 0;
            else if (channel.name == "Z")
                image.floats(c)[s] = 1.0f + float(s);
            else
                image.floats(c)[s] = fpc::is_subpixel_mask_channel(channel.name) ? 0.0f : 0.25f;
        }
    }
    return image;
}

TEST(FpctoolSubpixelMasks, ErrorsNameTheFileAndPart)
{
    // Bad files with OpenDCX masks, made here: every error is one line naming the file and
    // part as the reader does ("in.exr" part 0), and the channel where the core names one.
    const std::string dir = test_dir();
    using fpc::PixelType;
    const std::string no_alpha = dir + "/no_alpha.exr", half_mask = dir + "/half_mask.exr",
                      uint_flags = dir + "/uint_flags.exr", bad_alpha = dir + "/bad_alpha.exr",
                      good = dir + "/good.exr";
    fpc::write_deep_exr(
        no_alpha,
        masked_with_channels({{"R"}, {"G"}, {"B"}, {"Z"}, {"deepabuf.sp1"}, {"deepabuf.sp2"}}));
    fpc::write_deep_exr(half_mask, masked_with_channels({{"R"},
                                                         {"G"},
                                                         {"B"},
                                                         {"A"},
                                                         {"Z"},
                                                         {"deepabuf.sp1", PixelType::Half},
                                                         {"deepabuf.sp2"}}));
    fpc::write_deep_exr(uint_flags, masked_with_channels({{"R"},
                                                          {"G"},
                                                          {"B"},
                                                          {"A"},
                                                          {"Z"},
                                                          {"deepabuf.sp1"},
                                                          {"deepabuf.sp2"},
                                                          {"deepmeta.flags", PixelType::Uint}}));
    fpc::write_deep_exr(good, fpc_test::masked_image({{{0.25f, 0.25f, 0.25f, 0.5f, 1.0f, 0}},
                                                      {{0.25f, 0.25f, 0.25f, 0.5f, 1.0f, 0}}}));
    fpc::write_deep_exr(bad_alpha,
                        fpc_test::masked_image({{{0.25f, 0.25f, 0.25f, 0.5f, 1.0f, 0}},
                                                {{0.25f, 0.25f, 0.25f, 0.5f, 1.0f, 0},
                                                 {0.25f, 0.25f, 0.25f, 1.5f, 2.0f, 0}}}));
    const auto part0 = [](const std::string& path) { return "\"" + path + "\" part 0"; };
    const std::set<std::string> inputs = listing(dir);
    const std::string out = dir + "/out.exr";

    expect_failure(run_fpctool(dir, {no_alpha, "--flatten", "-o", out}), 1,
                   {part0(no_alpha) + ": ", "no associated alpha"});
    expect_failure(run_fpctool(dir, {no_alpha, "--tidy", "-o", out}), 1,
                   {part0(no_alpha) + ": ", "no alpha channel"});
    expect_failure(
        run_fpctool(dir, {good, no_alpha, "--deepholdout", "-o", out}), 1,
        {part0(good) + " held out by " + part0(no_alpha) + ": ", "holdout image has no alpha"});
    expect_failure(
        run_fpctool(dir, {no_alpha, good, "--deepholdout", "-o", out}), 1,
        {part0(no_alpha) + " held out by " + part0(good) + ": ", "main image has no alpha"});
    const RunResult merge = run_fpctool(dir, {good, no_alpha, "--deepmerge", "-o", out});
    expect_failure(merge, 1, {part0(no_alpha) + " has no alpha channel"});
    EXPECT_EQ(merge.err.find("\"\""), std::string::npos) << merge.err;
    expect_failure(run_fpctool(dir, {half_mask, "--flatten", "-o", out}), 1,
                   {part0(half_mask) + ": ", "\"deepabuf.sp1\"", "float"});
    expect_failure(run_fpctool(dir, {uint_flags, "--flatten", "-o", out}), 1,
                   {part0(uint_flags) + ": ", "\"deepmeta.flags\""});
    // The invalid-input policy names pixel, sample and channel (SPEC.md section 7).
    expect_failure(run_fpctool(dir, {bad_alpha, "--flatten", "-o", out}), 1,
                   {part0(bad_alpha) + ": ", "pixel (1, 0)", "sample 1", "\"A\""});
    EXPECT_EQ(listing(dir), inputs);
}

} // namespace
