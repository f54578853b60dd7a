// fpc::flatten_filtered: against `oiiotool IN --flatten --resize:filter=F SIZE` (run by the test)
// on tidy inputs, against the reference flatten then resample on any input, and the plain
// flatten for a box at the input resolution.
#include "random_deep.h"
#include "run_program.h"
#include "test_support.h"

#include <fpc/exr_reader.h>
#include <fpc/exr_writer.h>
#include <fpc/flatten.h>
#include <fpc/flatten_reference.h>
#include <fpc/resample.h>

#include <limits>
#include <random>

namespace {

using fpc::Box2i;
using fpc::DeepImage;
using fpc::FlatImage;

/// The CPU's rules, whether or not a GPU is there (Backend::Auto would take it).
constexpr fpc::Exec k_cpu{fpc::Backend::Cpu, 0};

Box2i box(int x, int y, int w, int h)
{
    return {x, y, x + w - 1, y + h - 1};
}

/// Point samples at strictly increasing depths, one alpha, no transparent emitters: the inputs
/// on which oiiotool's flatten is the spec's (SPEC.md section 8). (random_deep's depths can
/// coincide, and coincident samples merge in the spec but not in oiiotool.)
DeepImage tidy_deep(int width, int height, uint64_t seed, int xmin = 0, int ymin = 0)
{
    const Box2i window = box(xmin, ymin, width, height);
    DeepImage image(window, window, fpc::make_channel_table({{"R"}, {"G"}, {"B"}, {"A"}, {"Z"}}));
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<float> unit(0.0f, 1.0f);
    std::vector<uint32_t> counts(size_t(image.pixel_count()));
    for (uint32_t& c : counts)
        c = uint32_t(rng() % 6);
    image.set_sample_counts(counts.data());
    for (int64_t p = 0; p < image.pixel_count(); ++p) {
        float z = unit(rng);
        for (uint64_t i = image.offsets()[p]; i < image.offsets()[p + 1]; ++i) {
            z += 0.25f + unit(rng);
            const float a = unit(rng) < 0.1f ? 1.0f : 0.05f + 0.9f * unit(rng);
            image.floats(4)[i] = z;
            image.floats(3)[i] = a;
            for (int c = 0; c < 3; ++c)
                image.floats(c)[i] = a * unit(rng);
        }
    }
    image.set_state(fpc::DeepState::Tidy);
    return image;
}

/// Any input: volumes, overlaps, unsorted samples, per-channel alphas, ids.
DeepImage messy_deep(int width, int height, uint64_t seed, fpc_test::Alphas alphas)
{
    fpc_test::RandomDeepOptions o;
    o.width = width;
    o.height = height;
    o.seed = seed;
    o.alphas = alphas;
    o.ids = true;
    return fpc_test::random_deep(o);
}

/// Writes `deep` to dir/in.exr and runs
/// `oiiotool in.exr --flatten --resize:filter=F size -d float -o out.exr`; returns out.exr.
/// `deep` becomes what the file holds (half channels rounded), which both sides then read.
FlatImage oiiotool_flatten_resize(const std::string& dir, DeepImage& deep,
                                  const std::string& filter, const std::string& size)
{
    const std::string in = dir + "/in.exr", out = dir + "/out.exr";
    fpc::write_deep_exr(in, deep);
    deep = fpc::DeepExrReader(in).read_all();
    const fpc_test::RunResult run = fpc_test::run_program(
        dir, OIIOTOOL_PATH,
        {in, "--flatten", "--resize:filter=" + filter, size, "-d", "float", "-o", out});
    EXPECT_EQ(run.status, 0) << run.err;
    return fpc::read_flat_exr(out);
}

fpc::ResampleOptions options_for(const std::string& filter, const std::string& size,
                                 const Box2i& display)
{
    fpc::ResampleOptions options;
    options.filter = fpc::make_filter(filter);
    options.display_window = fpc::parse_resolution(size, display);
    return options;
}

TEST(FlattenFiltered, TidyInputsEqualOiiotoolFlattenThenResize)
{
    struct Case {
        const char* filter;
        const char* size;
        int width, height, xmin, ymin;
        Box2i display; ///< empty: the data window
    };
    const Case cases[] = {
        {"lanczos3", "50%", 40, 30, 0, 0, {}},
        {"box", "50%", 40, 30, 0, 0, {}},
        {"gaussian", "160%", 21, 17, 0, 0, {}},
        {"catmull-rom", "37x23", 40, 30, 0, 0, {}},
        {"mitchell", "55x61", 30, 25, 0, 0, {}},
        {"blackman-harris", "50%", 30, 26, 5, 3, box(0, 0, 44, 36)},
        {"sharp-gaussian", "130%", 24, 20, 9, 2, box(0, 0, 40, 30)},
        {"disk", "50%", 32, 32, 0, 0, {}},
    };
    uint64_t seed = 1;
    for (const Case& c : cases) {
        DeepImage deep = tidy_deep(c.width, c.height, seed++, c.xmin, c.ymin);
        if (!c.display.empty())
            deep = fpc_test::with_display(deep, c.display);
        const std::string dir = fpc_test::scratch_dir("flatten_filtered_oiiotool");
        const FlatImage ref = oiiotool_flatten_resize(dir, deep, c.filter, c.size);
        const FlatImage got =
            fpc::flatten_filtered(deep, options_for(c.filter, c.size, deep.display_window()));
        EXPECT_EQ(got.data_window(), ref.data_window()) << c.filter << " " << c.size;
        EXPECT_EQ(got.display_window(), ref.display_window()) << c.filter << " " << c.size;
        // Z differs by design (oiiotool blends it; resample.h), so colour and alpha only.
        EXPECT_TRUE(fpc_test::flat_near(got, ref, {1e-5, 0.0}, {"R", "G", "B", "A"}))
            << c.filter << " " << c.size;
    }
}

TEST(FlattenFiltered, BoxAtInputResolutionEqualsPlainFlattenExactly)
{
    for (auto alphas : {fpc_test::Alphas::Single, fpc_test::Alphas::PerChannel}) {
        const DeepImage deep = messy_deep(23, 19, 5, alphas);
        fpc::ResampleOptions options;
        options.filter = fpc::make_filter("box");
        const FlatImage got = fpc::flatten_filtered(deep, options);
        FlatImage plain = fpc::make_flat_image(deep);
        fpc::flatten(plain, deep);
        EXPECT_TRUE(fpc_test::flat_near(got, plain, {0.0, 0.0}));
        // And so the reference flatten, to float rounding.
        EXPECT_TRUE(fpc_test::flat_near(got, fpc_test::reference_of(deep), {2e-6, 1e-6}));
    }
}

TEST(FlattenFiltered, DepthModesFillAndInverseApplyAfterTheFilter)
{
    // Six pixels in a row, box to three: each output pixel takes two. Pixel 0 is a volume
    // 200..300 at alpha 0.5, pixel 3 one from 4 to 6, the others are empty. The fill (100) lies
    // in front of the real depths and 1/z reverses their order, so filtering after either would
    // pick the wrong one: the filter must see +inf for "no depth" and plain z.
    constexpr float inf = std::numeric_limits<float>::infinity();
    const DeepImage deep = fpc_test::make_deep(
        {{"A"}, {"Z"}, {"ZBack"}}, {{{0.5, 200.0, 300.0}}, {}, {}, {{1.0, 4.0, 6.0}}, {}, {}});
    fpc::ResampleOptions options;
    options.filter = fpc::make_filter("box");
    options.display_window = box(0, 0, 3, 1);
    struct Case {
        bool inverse;
        float fill;
        float z[3], zback[3];
    };
    const Case cases[] = {
        {false, inf, {200.0f, 4.0f, inf}, {300.0f, 6.0f, inf}},
        {false, 100.0f, {200.0f, 4.0f, 100.0f}, {300.0f, 6.0f, 100.0f}},
        {true, inf, {1.0f / 200.0f, 1.0f / 4.0f, 0.0f}, {1.0f / 300.0f, 1.0f / 6.0f, 0.0f}},
        {true, 100.0f, {1.0f / 200.0f, 1.0f / 4.0f, 0.01f}, {1.0f / 300.0f, 1.0f / 6.0f, 0.01f}},
    };
    for (const Case& c : cases) {
        SCOPED_TRACE(std::string("inverse ") + (c.inverse ? "on" : "off") + ", fill " +
                     std::to_string(c.fill));
        fpc::FlattenOptions flatten_options;
        flatten_options.z_mode = fpc::ZMode::Range;
        flatten_options.inverse_depth = c.inverse;
        flatten_options.empty_depth = c.fill;
        const FlatImage got = fpc::flatten_filtered(deep, options, flatten_options);
        ASSERT_EQ(got.data_window(), box(0, 0, 3, 1));
        const int a = got.find_channel("A"), z = got.find_channel("Z");
        const int zback = got.find_channel("ZBack");
        ASSERT_GE(zback, 0);
        // Alpha is the mean of the pair: (0.5 + 0) / 2, (0 + 1) / 2, 0.
        EXPECT_FLOAT_EQ(got.floats(a)[0], 0.25f);
        EXPECT_FLOAT_EQ(got.floats(a)[1], 0.5f);
        EXPECT_EQ(got.floats(a)[2], 0.0f);
        for (int x = 0; x < 3; ++x) {
            EXPECT_FLOAT_EQ(got.floats(z)[x], c.z[x]) << x;
            EXPECT_FLOAT_EQ(got.floats(zback)[x], c.zback[x]) << x;
        }
    }
}

/// The reference composite, then resample: what flatten_filtered must equal.
FlatImage composite_then_resample(const DeepImage& deep, const fpc::ResampleOptions& options)
{
    return fpc::resample(fpc_test::reference_of(deep), options);
}

TEST(FlattenFiltered, MergedFormEqualsCompositeThenFilter)
{
    struct Case {
        const char* size;
        int width, height;
    };
    // Shrinks by whole ratios (disjoint box footprints), on both axes or one.
    const Case cases[] = {
        {"50%", 40, 30}, {"25%x50%", 40, 30}, {"100%x50%", 21, 30}, {"10x7", 30, 21}};
    uint64_t seed = 10;
    for (auto alphas :
         {fpc_test::Alphas::Single, fpc_test::Alphas::PerChannel, fpc_test::Alphas::Layered})
        for (const Case& c : cases) {
            const DeepImage deep = messy_deep(c.width, c.height, seed++, alphas);
            const fpc::ResampleOptions options = options_for("box", c.size, deep.display_window());
            ASSERT_TRUE(fpc::flatten_filtered_is_merged(deep.data_window(), deep.display_window(),
                                                        options, {}, k_cpu))
                << c.size;
            const FlatImage got = fpc::flatten_filtered(deep, options, {}, {fpc::Backend::Cpu});
            // Z and ids exactly (the same sample is chosen); colour and alpha to float rounding.
            EXPECT_TRUE(
                fpc_test::flat_near(got, composite_then_resample(deep, options), {2e-6, 1e-6}))
                << c.size;
        }
}

/// Without Z the ids come from the heaviest tap, and a tap outside the data window is an empty
/// pixel that can be the heaviest (resample.h): the merged form takes the ids the gather takes.
TEST(FlattenFiltered, MergedFormWithoutDepthTakesTheGathersIds)
{
    const DeepImage deep = fpc_test::without_depth(messy_deep(20, 14, 31, fpc_test::Alphas::Single),
                                                   box(-1, -1, 22, 16));
    const fpc::ResampleOptions options = options_for("box", "50%", deep.display_window());
    ASSERT_TRUE(fpc::flatten_filtered_is_merged(deep.data_window(), deep.display_window(), options,
                                                {}, k_cpu));
    const FlatImage got = fpc::flatten_filtered(deep, options, {}, k_cpu);
    const FlatImage want = composite_then_resample(deep, options);
    ASSERT_GE(want.find_channel("id"), 0);
    EXPECT_TRUE(fpc_test::flat_near(got, want, {2e-6, 1e-6}));
}

TEST(FlattenFiltered, WideKernelsCompositeThenGather)
{
    const DeepImage deep = messy_deep(30, 24, 41, fpc_test::Alphas::PerChannel);
    for (const char* filter : {"lanczos3", "triangle", "radial-lanczos3"}) {
        const fpc::ResampleOptions options = options_for(filter, "50%", deep.display_window());
        EXPECT_FALSE(fpc::flatten_filtered_is_merged(deep.data_window(), deep.display_window(),
                                                     options, {}, k_cpu))
            << filter;
        EXPECT_TRUE(fpc_test::flat_near(fpc::flatten_filtered(deep, options),
                                        composite_then_resample(deep, options), {2e-6, 1e-6}))
            << filter;
    }
    // Clamp is applied after the gather, so it never merges on the CPU.
    fpc::ResampleOptions clamped = options_for("box", "50%", deep.display_window());
    clamped.clamp = true;
    EXPECT_FALSE(fpc::flatten_filtered_is_merged(deep.data_window(), deep.display_window(), clamped,
                                                 {}, k_cpu));
    // Nor do depth options other than the defaults: the CPU's merged form has none.
    fpc::FlattenOptions inverse;
    inverse.inverse_depth = true;
    const fpc::ResampleOptions box_options = options_for("box", "50%", deep.display_window());
    EXPECT_FALSE(fpc::flatten_filtered_is_merged(deep.data_window(), deep.display_window(),
                                                 box_options, inverse, k_cpu));
    EXPECT_TRUE(fpc::flatten_filtered_is_merged(deep.data_window(), deep.display_window(),
                                                box_options, {}, k_cpu));
}

/// A scene rendered at k times the final resolution: k x k subpixels per final pixel, each with
/// its own fragments, flattened to the final size in one step.
TEST(FlattenFiltered, SupersampledInputFlattensToTheFinalSizeInOneStep)
{
    for (int k : {2, 3, 4}) {
        const int final_w = 13, final_h = 9;
        const DeepImage deep =
            messy_deep(final_w * k, final_h * k, uint64_t(100 + k), fpc_test::Alphas::Single);
        fpc::ResampleOptions options;
        options.filter = fpc::make_filter("box");
        options.display_window = box(0, 0, final_w, final_h);
        ASSERT_TRUE(fpc::flatten_filtered_is_merged(deep.data_window(), deep.display_window(),
                                                    options, {}, k_cpu));
        const FlatImage got = fpc::flatten_filtered(deep, options, {}, {fpc::Backend::Cpu});
        ASSERT_EQ(got.data_window(), box(0, 0, final_w, final_h));
        EXPECT_TRUE(fpc_test::flat_near(got, composite_then_resample(deep, options), {2e-6, 1e-6}))
            << "k = " << k;
        // Each final pixel is the mean of its k x k composited subpixels (the paper's box).
        const FlatImage sub = fpc_test::reference_of(deep);
        const int a = got.find_channel("A");
        for (int y = 0; y < final_h; ++y)
            for (int x = 0; x < final_w; ++x) {
                double mean = 0.0;
                for (int j = 0; j < k; ++j)
                    for (int i = 0; i < k; ++i)
                        mean += sub.floats(a)[sub.pixel_index(x * k + i, y * k + j)];
                mean /= double(k * k);
                ASSERT_NEAR(got.floats(a)[got.pixel_index(x, y)], mean, 2e-6) << x << "," << y;
            }
    }
}

TEST(FlattenFiltered, AnyFilterEqualsReferenceThenResample)
{
    const DeepImage deep = messy_deep(26, 20, 77, fpc_test::Alphas::RenderMan);
    for (const std::string& name : fpc::filter_names())
        for (const char* size : {"50%", "150%"}) {
            const fpc::ResampleOptions options = options_for(name, size, deep.display_window());
            EXPECT_TRUE(fpc_test::flat_near(fpc::flatten_filtered(deep, options),
                                            composite_then_resample(deep, options), {2e-6, 1e-6}))
                << name << " " << size;
        }
}

} // namespace
