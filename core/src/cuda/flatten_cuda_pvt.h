// The device-resident CUDA flatten behind cuda::flatten, for tests and benchmarks that keep data
// on the GPU. Plain C++ (no CUDA types): host entry -> dispatch (this class) -> kernels.
#pragma once

#include <fpc/config.h>
#include <fpc/deep_image.h>
#include <fpc/flat_image.h>
#include <fpc/flatten.h>

#include <algorithm>
#include <cstdint>
#include <iosfwd>
#include <memory>
#include <tuple>

FPC_NAMESPACE_BEGIN
namespace cuda {

/// Pixels of at most this many samples that the deep one pass (GpuSchedulePolicy::deep_one_pass)
/// finds out of order it sorts itself: those of one step, up to kDeepPassStepSortMax, in its
/// warp's registers, longer ones in shared memory where GpuSchedulePolicy::deep_sort_max_mean
/// lets it; longer ones still it leaves to the band sorts.
constexpr uint32_t kDeepPassSortMax = 512;
constexpr uint32_t kDeepPassStepSortMax = 128;
/// Samples per tile of the tile map (BandView::tile_first), the unit of the tiled kernels (FPC's
/// scan among them).
constexpr uint32_t kTile = 2048;
/// Pixels past the deep pass's length bound it lists for deep_long_kernel, at most (no more than
/// 511 can hold more than 1/512 of a chunk's samples each); past that it classifies them itself.
constexpr uint32_t kDeepLongMax = 1024;
/// Samples of a listed pixel per deep_long_kernel block: one step of each of its 8 warps.
constexpr uint32_t kDeepLongPart = 1024;

/// PPC gives each pixel of a chunk whose non-empty pixels hold at least kPpcGroupMinMean samples
/// on average a group of lanes that walk it together, 4 samples a lane a step: 4 lanes below a
/// mean of 80, 8 below 512, 16 above. H200, 64M sorted, Auto, G/s, groups of 4 / 8 / 16 against
/// a thread per pixel (staged, or the warp walk from a mean of 56): 16 97.4 / 77.0 / 42.8
/// against 107.8; 24 110.8 / 90.6 / 61.4 against 97.5; 48 107.7 / 101.9 / 88.2 against 71.2;
/// 96 105.9 / 112.4 / 105.4 against 92.3; 256 106.2 / 123.7 / 121.2 against 102.0; PPC forced
/// at 1024, 100.4 / 124.2 / 132.9 (docs/PERFORMANCE.md, "Seventeenth run"). Not when most of
/// the samples are in unsorted pixels: read through their order, a group of 8 gathers from 4
/// pixels' cache lines at once (64M unsorted at 256: 14.1 G/s against the warp walk's 22.8).
constexpr double kPpcGroupMinMean = 20.0;

/// The lanes PPC gives each pixel of a chunk whose non-empty pixels to composite hold `mean`
/// samples on average: a group's (kPpcGroupMinMean), or 1.
inline uint32_t ppc_group_lanes(double mean, bool mostly_unsorted)
{
    if (mostly_unsorted || mean < kPpcGroupMinMean)
        return 1u;
    return mean < 80.0 ? 4u : mean < 512.0 ? 8u : 16u;
}

/// When Schedule::Auto composites a chunk pixel-parallel on the GPU: when PPC would give each
/// of its pixels a warp (warp_per_pixel) and its deepest pixel holds at most
/// warp_pixel_max_depth_share of its samples; else when its pixels are shallow and even (mean depth
/// of non-empty pixels at most pixel_max_mean; when at least half the chunk's samples are in
/// unsorted pixels, at most unsorted_pixel_max_mean or from unsorted_walk_min_mean to
/// unsorted_walk_max_mean; deepest pixel at most pixel_max_depth) and there are enough of them to
/// fill the device (non-empty ones times the lanes each gets, ppc_group_lanes, at least
/// pixel_min_pixels); otherwise fragment-parallel. Printable and comparable (STYLE 7).
struct GpuSchedulePolicy {
    /// Measured side by side on an H100 (docs/PERFORMANCE.md, Figure 4 at 64M fragments): on
    /// sorted input the warp-staged PPC beats FPC up to a mean depth of 64 (at 16: 81.8 G/s
    /// against 44.1); past a mean of 56 its warps walk their pixels with every lane, and PPC
    /// beats FPC at every depth measured (96: 90.4 against 61.4; 256: 99.1 against 67.5; 1024,
    /// deepest pixel about 1150: 86.0 against 69.1); at 4096 a 64M chunk has too few pixels for
    /// it (pixel_min_pixels). On unsorted input, where PPC reads each pixel through its sorted
    /// order, PPC wins up to 8 (25.1 against 21.9), the two are even at 10 and FPC wins from 12
    /// on (15.4 against 13.6 at 16) until the warps walk their pixels: walked from a mean of 24,
    /// PPC gave 26.4 against 25.8 at 48, 30.7 against 26.7 at 96, 22.5 against 20.8 at 256
    /// (where a window to 256 missed, the chunk's mean being just past it), 18.6 at 512 (FPC:
    /// 20.8 at 256, 22.2 at 1024) and 18.5 against 22.2 at 1024.
    double pixel_max_mean = 1024.0;
    double unsorted_pixel_max_mean = 11.0;
    double unsorted_walk_min_mean = 48.0;
    double unsorted_walk_max_mean = 384.0;
    uint32_t pixel_max_depth = 2048;
    /// The fewest lanes PPC's pixels must give (a thread each, or a group's: ppc_group_lanes).
    /// One thread per pixel: at 1M fragments of mean depth 64 (16,384 pixels) PPC gave 8.7 G/s
    /// against FPC's 15.8; at 65,536 pixels (mean 16) 18.0 against 15.8; even at 32,942; at
    /// 43,890 (mean 24, sorted) 18.9-19.8 against 16.7-18.0 in three H100 sweeps, where 49,152
    /// had sent the chunk to FPC (Auto 0.886 of PPC in the last).
    uint64_t pixel_min_pixels = 40000;
    /// Chunks of at most this many samples per pixel (empty pixels counted) go through the one
    /// pass that sorts, composites and finishes each short pixel in one read (shallow_pvt.cuh),
    /// under Auto and Pixel when the options are the defaults and one compositing pass does. On
    /// an H100 at depth 1 it gave 52.8 G/s against 33.6 sorted. Since its warps sort their
    /// unsorted pixels together (H200, 64M, G/s, against the statistics pass and the band
    /// sorts): sorted 3 103.4 against 87.6, 4 109.1 against 84.1; unsorted 3 50.1 against
    /// 32.8, 4 51.1 against 34.1. At 6 and 8 its thread per pixel loses on sorted input (82.3
    /// against 98.9, 62.1 against 103.4) though it gains on unsorted (46.4 against 37.6).
    double one_pass_max_mean = 4.5;
    /// Chunks of at most this many samples per pixel (empty pixels counted) that the one pass
    /// does not take are classified pixel by pixel in the statistics pass (a thread per pixel,
    /// a warp per pixel past 64 samples): one launch in place of the flags' clearing, the tile
    /// map and the sample-parallel classify_kernel. Against 8 on an H200 (64M fragments, Auto,
    /// G/s): sorted depth 12 87.0 -> 110.3, 16 86.4 -> 109.3, 24 85.7 -> 99.3, 32 82.2 -> 91.9;
    /// unsorted 12 26.1 -> 28.8, 32 23.5 -> 24.3; 1M sorted 16 17.2 -> 22.3. At 64 the tiled
    /// classify is as fast (thread per pixel: 62.1 against 61.1 sorted, 14.2 against 14.7 at 1M).
    double classify_max_mean = 32.0;
    /// Sorted chunks of warp_pixel_min_pixels to warp_pixel_max_pixels pixels (empty ones
    /// counted) whose non-empty ones hold at least warp_pixel_min_mean samples on average
    /// composite a pixel per warp (PPC's warp walk, 128 samples a step), under Auto and Pixel:
    /// the walk of 32 pixels a warp leaves the device underfilled there. H100, sorted, G/s, a
    /// warp per pixel against the schedule it replaced: 64M, mean 1024 (65,536 pixels) 110.9
    /// against 85.7 (32 pixels a warp), 4096 (16,384) 112.7 against FPC's 72.7, 256 (262,144)
    /// 97.8 against 99.2, 64 (1M pixels) 60.2 against 72.4; 1M, against FPC, 48 17.8 against
    /// 16.6, 128 19.0 against 14.6, 1024 (1,024 pixels) 19.5 against 17.8, 4096 (256) 13.4
    /// against 19.1, 32 even, 24 16.5 against 18.5. On unsorted input it lost at 64M (1024: 13.7
    /// against FPC's 22.3; 4096: 7.5 against 18.4) and gained at most 18 % at 1M.
    double warp_pixel_min_mean = 40.0;
    uint64_t warp_pixel_min_pixels = 1024;
    uint64_t warp_pixel_max_pixels = 200000;
    /// One warp walks the deepest pixel 128 samples a step while the device walks some
    /// thousands of warps at once, so that pixel must be a small share of the chunk's samples
    /// or it is the whole run. H200, one pixel of 8,000 samples (`fig4 --tail 8000`), ms, a warp
    /// per pixel against FPC: 1M mean 48 0.122 against 0.076, 1024 0.102 against 0.063; 64M
    /// 1024 0.567 against 0.853, 4096 0.554 against 0.838. 1/512 keeps the 1M runs' deepest
    /// pixels (about 1,150 at a mean of 1024) and the 64M ones, and sends the 1M tails to FPC.
    double warp_pixel_max_depth_share = 1.0 / 512.0;
    /// Chunks of the size that gets a warp per pixel (warp_per_pixel) and of mean depth at least
    /// deep_pass_min_mean (empty pixels counted) take the deep one pass first, under Auto and Pixel
    /// when the options are the defaults and one compositing pass does (deep_pass_pvt.cuh): a warp
    /// per pixel checks the order as it composites and finishes each sorted pixel of at most
    /// deep_pass_max_depth samples, and classifies the rest, in one launch where the statistics
    /// pass, the tile map, classify_kernel and the PPC pass took four. H100, Auto, G/s, against
    /// those four: 1M sorted mean 48 16.9 -> 24.6, 64 18.4 -> 30.2, 1024 18.8 -> 29.0 (36 us); 64M
    /// sorted 1024 112.9 -> 137.6, 4096 116.0 -> 136.4. Unsorted pixels of at most
    /// kDeepPassSortMax samples it sorts itself (one step in registers: 1M unsorted 48 7.7 ->
    /// 13.2, 64 7.8 -> 16.5; longer ones: deep_sort_max_mean); chunks with longer ones still take
    /// the band sorts for those. Its window of pixels is warp_per_pixel's: past 200,000 pixels it
    /// gained on sorted chunks (64M 96 89.5 -> 106.3, 256 99.3 -> 124.9) but cost unsorted ones
    /// the wasted read (64M 64 27.0 -> 19.0, 256 22.7 -> 21.2), and at a mean of 32 sorted ones
    /// too (64M 87.0 -> 38.5).
    bool deep_one_pass = true;
    /// Under Auto, when the deep one pass leaves at most this many pixels (unsorted ones past
    /// kDeepPassSortMax, in the main; the shallow one's too, thread_pixel_max_depth_share),
    /// each gets a warp in PPC, which skips the finished ones,
    /// where FPC would read the whole chunk; more are left to pick(). H100, unsorted, G/s, a warp
    /// each against pick()'s FPC: 1M mean 96 (a few pixels left) 10.7 against 9.3, 256 (4,096
    /// left) 9.5 against 8.6, 1024 (1,024) 9.2 against 8.0; but 64M 4096 (16,384) 7.6 against
    /// 19.5 and 1024 (65,536) 13.8 against 22.2.
    uint64_t deep_rest_max_pixels = 8192;
    /// The deep one pass sorts out-of-order pixels past one step (kDeepPassStepSortMax, up to
    /// kDeepPassSortMax) in shared memory in chunks of at most this mean depth (empty pixels
    /// counted), where such pixels are common; deeper chunks, of few pixels that fit, take the
    /// kernel without that sort, whose walk keeps its registers. H100, Auto, G/s, against the
    /// band sorts: 1M unsorted mean 96 10.7 -> 16.4, 128 9.8 -> 13.0, 256 9.2 -> 9.7 (H200: 9.9
    /// -> 15.1, 9.1 -> 12.4, 8.3 -> 10.3); the sorting kernel on 64M sorted 1024 cost 5 % (123.3
    /// against 130.4).
    double deep_sort_max_mean = 512.0;
    /// The deep one pass takes chunks from this mean depth (empty pixels counted; its window of
    /// pixels is warp_per_pixel's), below warp_pixel_min_mean: finishing every pixel in one
    /// launch outweighs the warps' idle lanes from about 28 samples. H100, 1M, Auto, G/s, the
    /// deep pass against the schedules of a thread per pixel (31 repetitions): sorted mean 26
    /// 16.8 against 18.6, 28 17.8 against 17.1, 30 19.4 / 17.3, 32 19.0 / 17.2, 36 19.3 / 15.7, 40
    /// (39.9, below warp_pixel_min_mean) 23.8 / 15.2; unsorted 26 8.9 / 9.1, 28 9.6 / 8.7, 32
    /// 10.3 / 8.2, 36 11.2 / 7.9. From 16 it lost (16: 13.2 against 20.7; unsorted 6.0 / 8.9).
    double deep_pass_min_mean = 27.0;
    /// Chunks of fewer pixels than warp_pixel_min_pixels and of mean depth at least
    /// deep_block_min_mean (empty pixels counted) take the deep one pass with a block per pixel
    /// (deep_block_pvt.cuh), under the deep pass's conditions; it finishes the sorted pixels of
    /// at most deep_block_max_depth_share of the chunk's samples and, as the deep pass does, lists
    /// longer ones for deep_long_kernel (a block per 1,024 of their samples). H100, 1M, Auto, G/s,
    /// against pick()'s FPC: sorted mean 2048 (529 pixels) 16.0 -> 27.0, 4096 (256) 16.3 -> 27.1;
    /// unsorted, which it leaves to the band sorts, 6.5 -> 6.4 at 4096. For the 1,024 pixels of
    /// mean 1024 it gave what the warp per pixel gives (27.0). With one pixel of 20,000 samples
    /// among them (`fig4 --tail 20000`, H200) it finishes that one too: sorted 2048 and 4096
    /// 18.3 and 18.9 against FPC's 15.8 and 15.6; unsorted 4.0 against 4.1 (its warps classify
    /// a part each; warp 0 alone, 3.1 and 2.8).
    double deep_block_min_mean = 1024.0;
    double deep_block_max_depth_share = 1.0 / 32.0;
    /// Chunks past one_pass_max_mean that the statistics pass finds mostly unsorted (at least
    /// half their samples in unsorted pixels) and of at most this mean depth (empty pixels
    /// counted) take the one pass after it, where its warps sort their pixels together, in place
    /// of the rank sort and PPC through the order; sorted ones keep the staged PPC. H200, Auto,
    /// G/s, against the rank sort: 64M unsorted 6 38.8 -> 40.3, 8 33.0 -> 39.4; 1M 6 10.8 ->
    /// 13.0, 8 10.0 -> 13.0. At 12 it lost at 64M (27.1 -> 20.3) though it gained at 1M (9.1 ->
    /// 11.6).
    double unsorted_one_pass_max_mean = 8.5;
    /// When a one pass leaves few pixels (deep_rest_max_pixels) in a chunk too large for a warp
    /// per pixel, PPC gives each a thread if the longest holds at most this share of the chunk's
    /// samples, else FPC reads the whole chunk: a thread walks about 170 ns a sample, and FPC's
    /// read of 64M fragments at depth 1 costs about 1.9 ms more than PPC's pass over the
    /// finished pixels (H200; with one pixel of 40,000 samples a thread each gave 6.0 G/s
    /// against FPC's 10.4). H100, 64M sorted, one pixel of 3,000 samples (`fig4 --tail 3000`),
    /// against FPC: depth 1 16.6 -> 26.6 G/s, 2 22.4 -> 37.5.
    double thread_pixel_max_depth_share = 1.0 / 8192.0;
    /// Chunks of fewer than small_one_pass_max_pixels pixels take the one pass up to this mean
    /// depth (empty pixels counted), sorted or not: there the launches and waits it saves
    /// outweigh its thread per pixel's walk. H100, Auto, G/s, against the statistics pass and
    /// the rank sort or the staged PPC: 1M (131,000-175,000 pixels) unsorted 6 13.4 -> 18.9, 8
    /// 13.2 -> 16.9, sorted even (22.2, 22.6). Larger chunks lost sorted: under 1M pixels, 4M
    /// fragments at 8 (524,000 pixels) 44.1 -> 35.2; under 4M pixels, 16M at 8 75.5 -> 51.0.
    double small_one_pass_max_mean = 8.5;
    uint64_t small_one_pass_max_pixels = 200000;

    /// Whether a chunk of this many pixels holding this many samples each on average (empty
    /// ones counted) takes the shallow one pass from the start.
    bool shallow_pass(uint64_t pixels, double mean_depth) const
    {
        return mean_depth <= one_pass_max_mean ||
               (pixels < small_one_pass_max_pixels && mean_depth <= small_one_pass_max_mean);
    }

    /// Whether a chunk of this many pixels holding this many samples each on average (empty
    /// ones counted) takes the deep one pass.
    bool deep_pass(uint64_t pixels, double mean_depth) const
    {
        return deep_one_pass && mean_depth >= deep_pass_min_mean && warp_pixel_window(pixels);
    }

    /// Whether a chunk of this many pixels holding this many samples each on average (empty
    /// ones counted) takes the deep one pass with a block per pixel.
    bool deep_block(uint64_t pixels, double mean_depth) const
    {
        return deep_one_pass && mean_depth >= deep_block_min_mean && pixels < warp_pixel_min_pixels;
    }

    /// The deepest pixel the deep one pass with a block per pixel takes in a chunk of this many
    /// samples.
    uint32_t deep_block_max_depth(uint64_t samples) const
    {
        return share_of(deep_block_max_depth_share, samples);
    }

    /// The deepest pixel the deep one pass takes in a chunk of this many samples: the one that
    /// pick() would still give a warp (warp_pixel_max_depth_share).
    uint32_t deep_pass_max_depth(uint64_t samples) const
    {
        return share_of(warp_pixel_max_depth_share, samples);
    }

    /// The deepest pixel PPC gives a thread of its own when a one pass leaves few in a chunk
    /// of this many samples too large for a warp per pixel.
    uint32_t thread_pixel_max_depth(uint64_t samples) const
    {
        return share_of(thread_pixel_max_depth_share, samples);
    }

    /// Whether PPC gives each of a chunk's pixels a warp.
    bool warp_per_pixel(uint64_t pixels, double mean_depth, bool mostly_unsorted) const
    {
        return !mostly_unsorted && mean_depth >= warp_pixel_min_mean && warp_pixel_window(pixels);
    }

    /// Whether a chunk of this many pixels is of the size that gets a warp per pixel.
    bool warp_pixel_window(uint64_t pixels) const
    {
        return pixels >= warp_pixel_min_pixels && pixels < warp_pixel_max_pixels;
    }

    /// The schedule for a chunk with these statistics.
    Schedule pick(uint64_t pixels, uint64_t nonempty_pixels, double mean_depth, uint32_t max_depth,
                  bool mostly_unsorted) const
    {
        if (warp_per_pixel(pixels, mean_depth, mostly_unsorted))
            return double(max_depth) <=
                           warp_pixel_max_depth_share * mean_depth * double(nonempty_pixels)
                       ? Schedule::Pixel
                       : Schedule::Fragment;
        const bool pixel_mean = mostly_unsorted ? mean_depth <= unsorted_pixel_max_mean ||
                                                      (mean_depth >= unsorted_walk_min_mean &&
                                                       mean_depth <= unsorted_walk_max_mean)
                                                : mean_depth <= pixel_max_mean;
        const bool fills_device =
            nonempty_pixels * ppc_group_lanes(mean_depth, mostly_unsorted) >= pixel_min_pixels;
        return fills_device && pixel_mean && max_depth <= pixel_max_depth ? Schedule::Pixel
                                                                          : Schedule::Fragment;
    }

private:
    /// Every threshold, in declaration order: what == compares.
    auto fields() const
    {
        return std::tie(pixel_max_mean, unsorted_pixel_max_mean, unsorted_walk_min_mean,
                        unsorted_walk_max_mean, pixel_max_depth, pixel_min_pixels,
                        one_pass_max_mean, classify_max_mean, warp_pixel_min_mean,
                        warp_pixel_min_pixels, warp_pixel_max_pixels, warp_pixel_max_depth_share,
                        deep_one_pass, deep_rest_max_pixels, deep_sort_max_mean, deep_pass_min_mean,
                        deep_block_min_mean, deep_block_max_depth_share, unsorted_one_pass_max_mean,
                        thread_pixel_max_depth_share, small_one_pass_max_mean,
                        small_one_pass_max_pixels);
    }

    /// `share` of this many samples, as a count of them (at most 2^32 - 1).
    static uint32_t share_of(double share, uint64_t samples)
    {
        return uint32_t(std::min(share * double(samples), 4294967295.0));
    }

public:
    friend bool operator==(const GpuSchedulePolicy& a, const GpuSchedulePolicy& b)
    {
        return a.fields() == b.fields();
    }
    friend bool operator!=(const GpuSchedulePolicy& a, const GpuSchedulePolicy& b)
    {
        return !(a == b);
    }
};
std::ostream& operator<<(std::ostream& os, const GpuSchedulePolicy& policy);

/// What the last run() found and did.
struct GpuRunStats {
    int64_t pixels = 0;
    int64_t nonempty_pixels = 0;
    uint64_t samples = 0;
    uint32_t max_depth = 0;
    int64_t unsorted_pixels = 0;
    uint64_t unsorted_samples = 0;
    int64_t general_pixels = 0; ///< pixels with volumes or coincident depths
    uint64_t general_samples = 0;
    /// Non-empty pixels a one pass finished (shallow_pvt.cuh, deep_pass_pvt.cuh), and how many
    /// of them it sorted itself; the unsorted and general counts above are of the pixels it
    /// left, the others of the whole chunk.
    int64_t one_pass_pixels = 0;
    int64_t one_pass_sorted = 0;
    /// Pixels past the deep one pass's length bound that deep_long_kernel walked (the others it
    /// listed were out of order in their first step).
    int64_t long_walked = 0;
    /// Lanes the PPC pass gave each pixel (ppc_group_lanes; 32 for a warp per pixel), 0 when
    /// none ran.
    uint32_t ppc_lanes = 0;
    Schedule schedule = Schedule::Auto; ///< the schedule that ran (never Auto)
    /// Unsorted pixels given to the sorts that composite them where they sort them
    /// (sort_composite_pvt.cuh), and of those the ones they finished: not those with volumes,
    /// shared depths or NaNs. Last: an older library under newer binaries (device_run.sh's
    /// compare) keeps the fields above.
    int64_t sort_composited = 0;
    int64_t sort_finished = 0;
};
std::ostream& operator<<(std::ostream& os, const GpuRunStats& stats);

/// Device buffers, a stream and workspace, kept across calls. Not thread safe: one per thread
/// (thread_flattener()).
class Flattener {
public:
    Flattener();
    ~Flattener();
    Flattener(const Flattener&) = delete;
    Flattener& operator=(const Flattener&) = delete;

    /// Largest chunk upload() takes, in samples and in pixels.
    static constexpr uint64_t kMaxSamples = uint64_t(1) << 27;
    static constexpr int64_t kMaxPixels = int64_t(1) << 27;
    /// cuda::flatten cuts bands into chunks of whole rows of about this many samples at most
    /// (device memory: ~30 bytes per sample, ~430 per sample of the general path).
    static constexpr uint64_t kChunkSamples = uint64_t(1) << 26;

    /// Uploads rows [y0, y1] (absolute, inclusive) of src as device-resident planar arrays.
    /// Throws Error(OutOfMemory) beyond kMaxSamples / kMaxPixels or the device's memory.
    void upload(const DeepImage& src, int y0, int y1);
    /// Flattens the uploaded chunk on the device; the results stay there. Synchronises with the
    /// device to plan (it reads sample statistics back), so it returns with all work issued.
    void run(const FlattenOptions& options, const GpuSchedulePolicy& policy = {});
    /// Copies the results of the last run() into dst's rows of the chunk and waits for them.
    void download(FlatImage& dst);
    /// Copies output channel `output` (flatten_channels order) of the last run() into device
    /// memory at `device_dst`: the chunk's pixels row after row, 4 bytes each, issued on this
    /// Flattener's stream (synchronize() before reading it from another stream).
    void copy_output(int output, void* device_dst);
    /// Waits for all work issued on this Flattener's stream.
    void synchronize();

    /// Where the last run()'s outputs lie on the device: output o (flatten_channels order) at
    /// base + o * plane_stride, the chunk's `pixels` pixels row after row, 4 bytes each (float
    /// or UINT bits). Valid until the next run(); written on this Flattener's stream
    /// (synchronize() before reading them from another stream).
    struct OutputPlanes {
        const uint32_t* base = nullptr;
        int64_t plane_stride = 0;
        int64_t pixels = 0;
    };
    OutputPlanes output_planes() const;

    const GpuRunStats& stats() const;

private:
    struct Impl;
    std::unique_ptr<Impl> m_impl;
};

/// The calling thread's Flattener.
Flattener& thread_flattener();

/// The last row of the chunk that starts at row y of src: whole rows, as many as one pass of a
/// Flattener takes (kMaxPixels, `max_samples`), at least row y. Tests pass a small
/// `max_samples` to get many chunks.
int chunk_last_row(const DeepImage& src, int y, uint64_t max_samples = Flattener::kChunkSamples);

} // namespace cuda
FPC_NAMESPACE_END
