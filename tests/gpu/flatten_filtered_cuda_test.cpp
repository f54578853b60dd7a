// fpc::flatten_filtered on the GPU (Backend::Cuda: composite and filter on the device) equals
// the CPU's (Backend::Cpu: the merged form where footprints are disjoint, composite-then-gather
// otherwise; tested against the reference flatten, oiiotool and hand-computed values in
// tests/core/flatten_filtered_test.cpp) for every filter and several geometries, supersampled
// inputs, depth options, clamp and OpenDCX subpixel masks; a box at the input resolution is the
// plain flatten. The GPU's merged form (a box at a whole shrink ratio: each chunk of composited
// rows summed straight into the output rows it holds) equals the CPU for every chunking, under
// FlattenOptions and clamp too, and its chunks hold every output row's input rows (checked on
// the host, without a device). Tolerance: |gpu - cpu| <= 1e-5 + 1e-5 |cpu| on colour and alpha
// (both composite in double; the GPU stores each input pixel's composite in float before it
// filters, as the CPU's gather does), exactly on ids, and on Z and ZBack where the tests say so
// (outside the filtered z mode both take the front sample's depth). Skips where no CUDA device
// is usable, but for the host-only chunking test.
#include "cuda/flatten_cuda_pvt.h"
#include "cuda/resample_cuda.h"
#include "random_deep.h"
#include "require_cuda.h"
#include "resample_plan_pvt.h"
#include "test_support.h"

#include <fpc/error.h>
#include <fpc/exec.h>
#include <fpc/flatten.h>
#include <fpc/flatten_reference.h>
#include <fpc/resample.h>
#include <fpc/subpixel_mask.h>

#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <random>
#include <string>
#include <vector>

namespace {

using fpc::Box2i;
using fpc::DeepImage;
using fpc::FlatImage;

constexpr fpc_test::Tolerance k_cpu_gpu{1e-5, 1e-5};
constexpr fpc::Exec k_cpu{fpc::Backend::Cpu, 0};
constexpr fpc::Exec k_cuda{fpc::Backend::Cuda, 0};

Box2i box(int x, int y, int w, int h)
{
    return {x, y, x + w - 1, y + h - 1};
}

/// Any input: volumes, coincident and unsorted samples, opaque and zero alphas, ids.
DeepImage messy_deep(const Box2i& data, const Box2i& display, uint64_t seed,
                     fpc_test::Alphas alphas)
{
    fpc_test::RandomDeepOptions o;
    o.width = data.width();
    o.height = data.height();
    o.xmin = data.xmin;
    o.ymin = data.ymin;
    o.seed = seed;
    o.alphas = alphas;
    o.ids = true;
    const DeepImage image = fpc_test::random_deep(o);
    DeepImage out(data, display, image.channels());
    std::vector<uint32_t> counts(size_t(image.pixel_count()));
    for (int64_t p = 0; p < image.pixel_count(); ++p)
        counts[size_t(p)] = image.samples_in_pixel(p);
    out.set_sample_counts(counts.data());
    for (int c = 0; c < image.channel_count(); ++c) {
        const size_t n = image.sample_count();
        if (image.channels()[size_t(c)].type == fpc::PixelType::Uint)
            std::memcpy(out.uints(c), image.uints(c), n * sizeof(uint32_t));
        else
            std::memcpy(out.floats(c), image.floats(c), n * sizeof(float));
    }
    return out;
}

::testing::AssertionResult gpu_equals_cpu(const DeepImage& deep,
                                          const fpc::ResampleOptions& options,
                                          const fpc::FlattenOptions& flatten_options = {})
{
    const FlatImage cpu = fpc::flatten_filtered(deep, options, flatten_options, k_cpu);
    const FlatImage gpu = fpc::flatten_filtered(deep, options, flatten_options, k_cuda);
    if (!(gpu.data_window() == cpu.data_window()) ||
        !(gpu.display_window() == cpu.display_window()))
        return ::testing::AssertionFailure() << "windows differ";
    if (gpu.channel_count() != cpu.channel_count())
        return ::testing::AssertionFailure() << "channel counts differ";
    return fpc_test::flat_near(gpu, cpu, k_cpu_gpu);
}

struct Geometry {
    const char* what;
    Box2i data, display;
    const char* size;
};

/// Shrink, enlarge, 50%, non-integer and non-square ratios, data window != display window.
const Geometry k_geometries[] = {
    {"50%", box(0, 0, 40, 30), box(0, 0, 40, 30), "50%"},
    {"enlarge 150%", box(0, 0, 22, 18), box(0, 0, 22, 18), "150%"},
    {"shrink to 27x19", box(0, 0, 40, 30), box(0, 0, 40, 30), "27x19"},
    {"non-square 40%x75%", box(0, 0, 40, 30), box(0, 0, 40, 30), "40%x75%"},
    {"offset data, shrink 60%", box(5, 3, 30, 24), box(0, 0, 44, 34), "60%"},
    {"display origin, enlarge 130%", box(-4, 6, 20, 15), box(-6, 4, 26, 20), "130%"},
};

TEST(CudaFlattenFiltered, EveryFilterAndGeometryEqualsCpu)
{
    FPC_REQUIRE_CUDA();
    uint64_t seed = 1;
    for (const Geometry& g : k_geometries) {
        const DeepImage deep = messy_deep(g.data, g.display, seed++, fpc_test::Alphas::RenderMan);
        for (const std::string& name : fpc::filter_names())
            for (float width : {0.0f, 2.5f}) {
                fpc::ResampleOptions options;
                options.filter = fpc::make_filter(name, width);
                options.display_window = fpc::parse_resolution(g.size, deep.display_window());
                EXPECT_TRUE(gpu_equals_cpu(deep, options))
                    << g.what << ", " << name << " width " << width;
            }
    }
}

/// A render at k times the final resolution, flattened to the final size in one step: both take
/// their merged forms (asserted).
TEST(CudaFlattenFiltered, SupersampledInputEqualsCpuMergedForm)
{
    FPC_REQUIRE_CUDA();
    for (int k : {2, 3, 4})
        for (auto alphas : {fpc_test::Alphas::Single, fpc_test::Alphas::Layered}) {
            const int final_w = 13, final_h = 9;
            const Box2i window = box(0, 0, final_w * k, final_h * k);
            const DeepImage deep = messy_deep(window, window, uint64_t(100 + k), alphas);
            fpc::ResampleOptions options;
            options.filter = fpc::make_filter("box");
            options.display_window = box(0, 0, final_w, final_h);
            ASSERT_TRUE(fpc::flatten_filtered_is_merged(deep.data_window(), deep.display_window(),
                                                        options, {}, k_cpu));
            ASSERT_TRUE(fpc::flatten_filtered_is_merged(deep.data_window(), deep.display_window(),
                                                        options, {}, k_cuda));
            EXPECT_TRUE(gpu_equals_cpu(deep, options)) << "k = " << k;
            // Other kernels over the subpixels: composite then gather on both.
            options.filter = fpc::make_filter("gaussian", 1.5f);
            EXPECT_TRUE(gpu_equals_cpu(deep, options)) << "gaussian, k = " << k;
        }
}

/// Shrinks by a box at whole ratios (disjoint footprints): the GPU's merged form.
struct BoxShrink {
    const char* what;
    Box2i data, display;
    Box2i output_display;
    Box2i output_data; ///< empty: the default
};

/// k = 2, 3, 4; a data window inside a larger display window (footprints that lose rows to the
/// data window's edge); an output data window larger than needed (rows that read nothing).
const BoxShrink k_box_shrinks[] = {
    {"k = 2", box(0, 0, 26, 18), box(0, 0, 26, 18), box(0, 0, 13, 9), {}},
    {"k = 3", box(0, 0, 39, 27), box(0, 0, 39, 27), box(0, 0, 13, 9), {}},
    {"k = 4", box(0, 0, 52, 36), box(0, 0, 52, 36), box(0, 0, 13, 9), {}},
    {"k = 3, offset data", box(4, 5, 30, 23), box(0, 0, 39, 33), box(0, 0, 13, 11), {}},
    {"k = 2, output rows that read nothing", box(3, 4, 20, 14), box(0, 0, 26, 26),
     box(0, 0, 13, 13), box(0, 0, 13, 13)},
};

fpc::ResampleOptions box_options(const BoxShrink& c)
{
    fpc::ResampleOptions options;
    options.filter = fpc::make_filter("box");
    options.display_window = c.output_display;
    options.data_window = c.output_data;
    return options;
}

/// The samples of the first `rows` rows of src: a chunk limit that cuts after them.
uint64_t samples_in_rows(const DeepImage& src, int rows)
{
    return src.offsets()[int64_t(rows) * src.data_window().width()];
}

/// Chunk limits from one row per chunk (0: every cut lands inside a footprint of k > 1 rows)
/// through cuts in the middle of the second and third footprints, to one chunk.
std::vector<uint64_t> chunk_limits(const DeepImage& src)
{
    const int h = src.data_window().height();
    std::vector<uint64_t> limits = {0, fpc::cuda::Flattener::kChunkSamples};
    for (int rows : {1, 2, 3, 5, 7})
        if (rows < h)
            limits.push_back(samples_in_rows(src, rows));
    return limits;
}

/// Checks the chunks of the merged form against the plan's own tables: they follow each other
/// over every input row, the output rows go to them in order, each exactly once, and every tap
/// of an output row with a non-zero weight reads a row of its chunk.
::testing::AssertionResult
chunks_hold_every_footprint(const std::vector<fpc::cuda::detail::MergedChunk>& chunks,
                            const fpc::detail::ResamplePlan& plan, int input_rows)
{
    if (chunks.empty())
        return ::testing::AssertionFailure() << "no chunks";
    int next_row = 0, next_output = 0;
    for (const auto& c : chunks) {
        if (c.y0 != next_row || c.y1 < c.y0)
            return ::testing::AssertionFailure()
                   << "chunk " << c.y0 << ".." << c.y1 << " after row " << next_row - 1;
        if (c.oy0 != next_output || c.oy1 < c.oy0 - 1)
            return ::testing::AssertionFailure()
                   << "output rows " << c.oy0 << ".." << c.oy1 << " after row " << next_output - 1;
        const int taps = plan.y.taps();
        for (int oy = c.oy0; oy <= c.oy1; ++oy)
            for (int t = 0; t < taps; ++t) {
                const size_t k = size_t(oy) * size_t(taps) + size_t(t);
                const int s = plan.y.source[k];
                if (s >= 0 && plan.y.weight[k] != 0.0f && (s < c.y0 || s > c.y1))
                    return ::testing::AssertionFailure()
                           << "output row " << oy << " reads input row " << s
                           << ", outside its chunk " << c.y0 << ".." << c.y1;
            }
        next_row = c.y1 + 1;
        next_output = c.oy1 + 1;
    }
    if (next_row != input_rows || next_output != plan.data_window.height())
        return ::testing::AssertionFailure() << "the chunks end at input row " << next_row - 1
                                             << ", output row " << next_output - 1;
    return ::testing::AssertionSuccess();
}

TEST(CudaFlattenFilteredChunks, MergedChunksHoldEveryFootprint)
{
    // Host only (the chunking), so it runs without a device too.
    uint64_t seed = 300;
    for (const BoxShrink& c : k_box_shrinks) {
        const DeepImage deep = messy_deep(c.data, c.display, seed++, fpc_test::Alphas::Single);
        const fpc::detail::ResamplePlan plan =
            fpc::detail::make_resample_plan(c.data, c.display, box_options(c));
        ASSERT_TRUE(fpc::detail::merges_by_rows(plan, c.data)) << c.what;
        EXPECT_TRUE(fpc::flatten_filtered_is_merged(c.data, c.display, box_options(c), {}, k_cpu))
            << c.what;
        for (uint64_t limit : chunk_limits(deep)) {
            const auto chunks = fpc::cuda::detail::merged_chunks(deep, plan, limit);
            EXPECT_TRUE(chunks_hold_every_footprint(chunks, plan, c.data.height()))
                << c.what << ", limit " << limit;
            if (limit == 0) { // at least a chunk per output row that reads a row
                EXPECT_GE(chunks.size(), size_t(c.data.height() / 4)) << c.what;
            }
            if (limit == fpc::cuda::Flattener::kChunkSamples) {
                EXPECT_EQ(chunks.size(), size_t(1)) << c.what;
            }
        }
    }
    // Kernels whose footprints overlap do not merge.
    const BoxShrink& k2 = k_box_shrinks[0];
    fpc::ResampleOptions triangle = box_options(k2);
    triangle.filter = fpc::make_filter("triangle");
    EXPECT_FALSE(fpc::detail::merges_by_rows(
        fpc::detail::make_resample_plan(k2.data, k2.display, triangle), k2.data));
}

TEST(CudaFlattenFiltered, MergedFormEqualsCpuForBoxShrinks)
{
    FPC_REQUIRE_CUDA();
    uint64_t seed = 400;
    for (const BoxShrink& c : k_box_shrinks)
        for (auto alphas :
             {fpc_test::Alphas::Single, fpc_test::Alphas::PerChannel, fpc_test::Alphas::Layered}) {
            const DeepImage deep = messy_deep(c.data, c.display, seed++, alphas);
            const fpc::ResampleOptions options = box_options(c);
            ASSERT_TRUE(fpc::flatten_filtered_is_merged(c.data, c.display, options, {}, k_cuda))
                << c.what;
            ASSERT_TRUE(fpc::flatten_filtered_is_merged(c.data, c.display, options, {}, k_cpu))
                << c.what;
            EXPECT_TRUE(gpu_equals_cpu(deep, options)) << c.what;
            const FlatImage cpu = fpc::flatten_filtered(deep, options, {}, k_cpu);
            const FlatImage gpu = fpc::flatten_filtered(deep, options, {}, k_cuda);
            EXPECT_TRUE(fpc_test::flat_near(gpu, cpu, {}, {"Z", "ZBack"})) << c.what;
        }
}

/// Without Z the ids come from the heaviest tap, which can be a tap outside the data window (an
/// empty pixel): the GPU's merged form takes the CPU's ids.
TEST(CudaFlattenFiltered, MergedFormWithoutDepthEqualsCpu)
{
    FPC_REQUIRE_CUDA();
    const Box2i data = box(0, 0, 20, 14), display = box(-1, -1, 22, 16);
    const DeepImage deep =
        fpc_test::without_depth(messy_deep(data, data, 410, fpc_test::Alphas::PerChannel), display);
    fpc::ResampleOptions options;
    options.filter = fpc::make_filter("box");
    options.display_window = fpc::parse_resolution("50%", display);
    ASSERT_TRUE(fpc::flatten_filtered_is_merged(data, display, options, {}, k_cuda));
    ASSERT_TRUE(fpc::flatten_filtered_is_merged(data, display, options, {}, k_cpu));
    EXPECT_TRUE(gpu_equals_cpu(deep, options));
}

TEST(CudaFlattenFiltered, MergedFormIsIndependentOfChunking)
{
    FPC_REQUIRE_CUDA();
    uint64_t seed = 500;
    for (const BoxShrink& c : k_box_shrinks) {
        const DeepImage deep = messy_deep(c.data, c.display, seed++, fpc_test::Alphas::Layered);
        const fpc::ResampleOptions options = box_options(c);
        const fpc::detail::ResamplePlan plan =
            fpc::detail::make_resample_plan(c.data, c.display, options);
        const FlatImage cpu = fpc::flatten_filtered(deep, options, {}, k_cpu);
        const FlatImage one_chunk = fpc::cuda::flatten_filtered(deep, plan, false, {});
        for (uint64_t limit : chunk_limits(deep)) {
            ASSERT_FALSE(fpc::cuda::detail::merged_chunks(deep, plan, limit).empty());
            const FlatImage got = fpc::cuda::flatten_filtered(deep, plan, false, {}, limit);
            EXPECT_TRUE(fpc_test::flat_near(got, cpu, k_cpu_gpu)) << c.what << ", limit " << limit;
            EXPECT_TRUE(fpc_test::flat_near(got, one_chunk, k_cpu_gpu))
                << c.what << ", limit " << limit;
            // The chunks' composites and the sums differ at most by float rounding; the depth
            // and ids are the same sample's.
            EXPECT_TRUE(fpc_test::flat_near(got, one_chunk, {}, {"Z", "ZBack", "id"}))
                << c.what << ", limit " << limit;
        }
    }
}

TEST(CudaFlattenFiltered, MergedFormWithFlattenOptionsAndClampEqualsCpu)
{
    // The CPU composites, then gathers here (its merged form has the default options only);
    // the GPU merges, the CUDA flatten applying the options per input pixel.
    FPC_REQUIRE_CUDA();
    std::vector<fpc::FlattenOptions> cases(5);
    cases[0].z_mode = fpc::ZMode::Filtered;
    cases[1].inverse_depth = true;
    cases[1].empty_depth = 1000.0f;
    cases[2].z_mode = fpc::ZMode::Range;
    cases[2].empty_depth = 0.0f;
    cases[3].z_mode = fpc::ZMode::Opaque;
    cases[3].inverse_depth = true;
    cases[4].channel_rules = {{"G", fpc::ChannelPolicy::Max}};
    uint64_t seed = 600;
    for (const BoxShrink& c : {k_box_shrinks[1], k_box_shrinks[3]}) {
        const DeepImage deep = messy_deep(c.data, c.display, seed++, fpc_test::Alphas::Single);
        for (size_t i = 0; i < cases.size(); ++i)
            for (bool clamp : {false, true}) {
                fpc::ResampleOptions options = box_options(c);
                options.clamp = clamp;
                ASSERT_TRUE(
                    fpc::flatten_filtered_is_merged(c.data, c.display, options, cases[i], k_cuda));
                ASSERT_FALSE(
                    fpc::flatten_filtered_is_merged(c.data, c.display, options, cases[i], k_cpu));
                const FlatImage cpu = fpc::flatten_filtered(deep, options, cases[i], k_cpu);
                const fpc::detail::ResamplePlan plan =
                    fpc::detail::make_resample_plan(c.data, c.display, options);
                for (uint64_t limit :
                     {uint64_t(0), samples_in_rows(deep, 4), fpc::cuda::Flattener::kChunkSamples}) {
                    const FlatImage gpu =
                        fpc::cuda::flatten_filtered(deep, plan, clamp, cases[i], limit);
                    EXPECT_TRUE(fpc_test::flat_near(gpu, cpu, k_cpu_gpu))
                        << c.what << ", options " << i << (clamp ? ", clamp" : "") << ", limit "
                        << limit;
                    // The front or back sample's depth on both (the opaque and filtered
                    // modes compute theirs).
                    if (cases[i].z_mode == fpc::ZMode::Front ||
                        cases[i].z_mode == fpc::ZMode::Range) {
                        EXPECT_TRUE(fpc_test::flat_near(gpu, cpu, {}, {"Z", "ZBack"}))
                            << c.what << ", options " << i << (clamp ? ", clamp" : "") << ", limit "
                            << limit;
                    }
                }
                // And through the public entry.
                EXPECT_TRUE(gpu_equals_cpu(deep, options, cases[i]))
                    << c.what << ", options " << i << (clamp ? ", clamp" : "");
            }
    }
}

TEST(CudaFlattenFiltered, GatherFormIsIndependentOfChunking)
{
    // Kernels that do not merge: the chunks are copied into one flat image, then filtered.
    FPC_REQUIRE_CUDA();
    const DeepImage deep =
        messy_deep(box(0, 0, 30, 22), box(0, 0, 30, 22), 700, fpc_test::Alphas::PerChannel);
    for (const char* filter : {"lanczos3", "disk"}) {
        fpc::ResampleOptions options;
        options.filter = fpc::make_filter(filter);
        options.display_window = fpc::parse_resolution("50%", deep.display_window());
        ASSERT_FALSE(fpc::flatten_filtered_is_merged(deep.data_window(), deep.display_window(),
                                                     options, {}, k_cuda));
        const fpc::detail::ResamplePlan plan =
            fpc::detail::make_resample_plan(deep.data_window(), deep.display_window(), options);
        const FlatImage cpu = fpc::flatten_filtered(deep, options, {}, k_cpu);
        for (uint64_t limit : chunk_limits(deep))
            EXPECT_TRUE(fpc_test::flat_near(
                fpc::cuda::flatten_filtered(deep, plan, false, {}, limit), cpu, k_cpu_gpu))
                << filter << ", limit " << limit;
    }
}

TEST(CudaFlattenFiltered, BoxAtInputResolutionEqualsPlainFlatten)
{
    FPC_REQUIRE_CUDA();
    const DeepImage deep =
        messy_deep(box(3, 2, 30, 20), box(0, 0, 36, 24), 7, fpc_test::Alphas::PerChannel);
    fpc::ResampleOptions options;
    options.filter = fpc::make_filter("box");
    const FlatImage got = fpc::flatten_filtered(deep, options, {}, k_cuda);
    FlatImage plain = fpc::make_flat_image(deep);
    fpc::flatten(plain, deep, {}, k_cuda);
    EXPECT_TRUE(fpc_test::flat_near(got, plain, {})); // bit for bit
    // And the spec's flatten.
    EXPECT_TRUE(fpc_test::flat_near(got, fpc_test::reference_of(deep), k_cpu_gpu));
}

TEST(CudaFlattenFiltered, DepthOptionsPoliciesAndClampEqualCpu)
{
    FPC_REQUIRE_CUDA();
    const DeepImage deep =
        messy_deep(box(0, 0, 32, 24), box(0, 0, 32, 24), 51, fpc_test::Alphas::Single);
    std::vector<fpc::FlattenOptions> cases(5);
    cases[1].empty_depth = 1000.0f;
    cases[2].inverse_depth = true;
    cases[3].z_mode = fpc::ZMode::Range;
    cases[3].empty_depth = 0.0f;
    cases[4].z_mode = fpc::ZMode::Opaque;
    cases[4].inverse_depth = true;
    for (size_t i = 0; i < cases.size(); ++i)
        for (const char* filter : {"box", "lanczos3", "disk"})
            for (bool clamp : {false, true}) {
                fpc::ResampleOptions options;
                options.filter = fpc::make_filter(filter);
                options.display_window = fpc::parse_resolution("50%", deep.display_window());
                options.clamp = clamp;
                EXPECT_TRUE(gpu_equals_cpu(deep, options, cases[i]))
                    << "options " << i << ", " << filter << (clamp ? ", clamp" : "");
            }
}

TEST(CudaFlattenFiltered, FilteredZModeEqualsCpu)
{
    // The CUDA flatten has the filtered z mode (flatten_modes_cuda_test.cpp): composited on the
    // GPU, then filtered there, as the CPU composites then gathers.
    FPC_REQUIRE_CUDA();
    const DeepImage deep =
        messy_deep(box(0, 0, 24, 16), box(0, 0, 24, 16), 61, fpc_test::Alphas::Single);
    fpc::FlattenOptions filtered;
    filtered.z_mode = fpc::ZMode::Filtered;
    for (const char* filter : {"box", "triangle", "gaussian"}) {
        fpc::ResampleOptions options;
        options.filter = fpc::make_filter(filter);
        options.display_window = fpc::parse_resolution("50%", deep.display_window());
        EXPECT_TRUE(gpu_equals_cpu(deep, options, filtered)) << filter;
    }
}

float bits_as_float(uint32_t bits)
{
    float f = 0.0f;
    std::memcpy(&f, &bits, sizeof f);
    return f;
}

/// R G B A Z with OpenDCX masks: random coverage, some legacy (0), some full; a tenth of the
/// samples matte, a fifth additive (OpenDCX's flags, stored as the float value of the bits).
DeepImage masked_deep(int width, int height, uint64_t seed)
{
    const Box2i window = box(0, 0, width, height);
    DeepImage image(window, window,
                    fpc::make_channel_table({{"R"},
                                             {"G"},
                                             {"B"},
                                             {"A"},
                                             {"Z"},
                                             {"deepabuf.sp1"},
                                             {"deepabuf.sp2"},
                                             {"deepmeta.flags"}}));
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<float> unit(0.0f, 1.0f);
    std::vector<uint32_t> counts(size_t(image.pixel_count()));
    for (uint32_t& c : counts)
        c = uint32_t(rng() % 5);
    image.set_sample_counts(counts.data());
    for (uint64_t i = 0; i < image.sample_count(); ++i) {
        const float a = unit(rng) < 0.2f ? 1.0f : unit(rng);
        const uint64_t r = rng();
        const uint64_t mask = unit(rng) < 0.2f ? 0 : unit(rng) < 0.3f ? r & rng() : r;
        const float u = unit(rng);
        const float flags = u < 0.1f ? 2.0f : u < 0.3f ? 4.0f : 0.0f;
        const float values[] = {a * unit(rng),
                                a * unit(rng),
                                a * unit(rng),
                                a,
                                10.0f * unit(rng),
                                bits_as_float(uint32_t(mask)),
                                bits_as_float(uint32_t(mask >> 32)),
                                flags};
        for (int c = 0; c < 8; ++c)
            image.floats(c)[i] = values[c];
    }
    return image;
}

TEST(CudaFlattenFiltered, SubpixelMasksEqualCpu)
{
    FPC_REQUIRE_CUDA();
    const DeepImage deep = masked_deep(12, 9, 71);
    for (const char* filter : {"", "box", "gaussian", "radial-lanczos3"}) {
        fpc::ResampleOptions options;
        if (*filter)
            options.filter = fpc::make_filter(filter, 1.0f);
        const FlatImage cpu = fpc::flatten_subpixel_masks(deep, options, {}, k_cpu);
        const FlatImage gpu = fpc::flatten_subpixel_masks(deep, options, {}, k_cuda);
        EXPECT_TRUE(fpc_test::flat_near(gpu, cpu, k_cpu_gpu)) << (*filter ? filter : "default");
    }
}

} // namespace
