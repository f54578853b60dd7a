// flatten_filtered on the GPU: composite on the device, then filter on the device, with no
// round trip to the host in between (cuda/resample_cuda.h).
//
// Merged form (fpc::detail::merges_by_rows: a separable kernel with disjoint footprints, e.g. a
// box at a whole shrink ratio): the input is cut into chunks of whole rows that cut no output
// row's footprint; the CUDA flatten composites each chunk, and right after it one gather
// computes every output row whose footprint lies in the chunk from the flatten's own output
// planes, each output pixel the sum of wy * wx times its input pixels' composites (the CPU
// merged form's weights and order). The only intermediate is the chunk's composite. That is
// the paper's merged sum with each input pixel's fragments summed first, into a float.
//
// Otherwise every chunk's composite is copied device to device into one flat image of the
// input's data window, which the Resampler then filters (the gather after compositing).
#include "cuda/flatten_cuda_pvt.h"
#include "cuda/resample_cuda.h"
#include "cuda/resample_cuda_pvt.h"

#include <limits>
#include <utility>
#include <vector>

FPC_NAMESPACE_BEGIN
namespace cuda {
namespace detail {

std::vector<MergedChunk> merged_chunks(const DeepImage& src, const fpc::detail::ResamplePlan& plan,
                                       uint64_t chunk_samples)
{
    const Box2i& dw = src.data_window();
    const int height = dw.height();
    const int64_t width = dw.width();
    const uint64_t* offsets = src.offsets();
    // footprints(y)[oy]: the input rows of output row oy, in order (merges_by_rows).
    const std::vector<std::pair<int, int>> rows = fpc::detail::footprints(plan.y);
    const auto reads_nothing = [&](int oy) {
        return rows[size_t(oy)].first > rows[size_t(oy)].second;
    };
    const int outputs = int(rows.size());
    std::vector<MergedChunk> chunks;
    int next = 0; // the first output row not yet given to a chunk
    for (int y0 = 0; y0 < height;) {
        int y1 = chunk_last_row(src, dw.ymin + y0, chunk_samples) - dw.ymin;
        for (int oy = next; y1 < height - 1 && oy < outputs; ++oy) {
            if (reads_nothing(oy))
                continue;
            const auto [first, last] = rows[size_t(oy)];
            if (first > y1)
                break;
            if (last > y1) // the cut falls inside this footprint
                y1 = first > y0 ? first - 1 : last;
        }
        const int64_t p0 = int64_t(y0) * width, p1 = int64_t(y1 + 1) * width;
        if (p1 - p0 > Flattener::kMaxPixels || offsets[p1] - offsets[p0] > Flattener::kMaxSamples)
            return {};
        MergedChunk chunk{y0, y1, next, next - 1};
        while (next < outputs &&
               (y1 == height - 1 || reads_nothing(next) || rows[size_t(next)].first <= y1))
            chunk.oy1 = next++;
        chunks.push_back(chunk);
        y0 = y1 + 1;
    }
    return chunks;
}

} // namespace detail

namespace {

using detail::MergedChunk;

/// Composites every chunk and computes the output rows whose footprints it holds.
void flatten_merged(Resampler& resampler, const std::vector<MergedChunk>& chunks,
                    const DeepImage& src, const FlattenOptions& options)
{
    Flattener& flattener = thread_flattener();
    const int ymin = src.data_window().ymin;
    for (const MergedChunk& chunk : chunks) {
        if (chunk.oy0 > chunk.oy1)
            continue; // no output row reads these rows
        flattener.upload(src, ymin + chunk.y0, ymin + chunk.y1);
        flattener.run(options);
        flattener.synchronize();
        const Flattener::OutputPlanes planes = flattener.output_planes();
        resampler.merge_rows(planes.base, planes.plane_stride, chunk.y0, chunk.oy0, chunk.oy1);
        // The next run() overwrites the planes.
        resampler.synchronize();
    }
}

/// Composites every chunk into one device-resident flat image of src's data window.
void flatten_into_input(Resampler& resampler, const std::vector<Channel>& channels,
                        const DeepImage& src, const FlattenOptions& options, uint64_t chunk_samples)
{
    const Box2i& dw = src.data_window();
    resampler.reserve_input(channels, dw);
    Flattener& flattener = thread_flattener();
    for (int y = dw.ymin; y <= dw.ymax;) {
        const int y1 = chunk_last_row(src, y, chunk_samples);
        flattener.upload(src, y, y1);
        flattener.run(options);
        const int64_t first = int64_t(y - dw.ymin) * dw.width();
        for (size_t c = 0; c < channels.size(); ++c)
            flattener.copy_output(int(c),
                                  static_cast<uint32_t*>(resampler.input_plane(int(c))) + first);
        y = y1 + 1;
    }
    flattener.synchronize();
}

} // namespace

FlatImage flatten_filtered(const DeepImage& src, const fpc::detail::ResamplePlan& plan, bool clamp,
                           const FlattenOptions& options, uint64_t chunk_samples)
{
    // resample's front and back folds need plain z with +inf for "no depth" (resample.h); the
    // fill and 1/z are applied to the filtered depths.
    FlattenOptions plain_depths = options;
    plain_depths.inverse_depth = false;
    plain_depths.empty_depth = std::numeric_limits<float>::infinity();
    const std::vector<Channel> channels = flatten_channels(src.channels(), plain_depths);
    FlatImage dst(plan.data_window, plan.display_window, channels);
    if (dst.pixel_count() == 0)
        return dst;
    Resampler& resampler = thread_resampler();
    const std::vector<MergedChunk> chunks = fpc::detail::merges_by_rows(plan, src.data_window())
                                                ? detail::merged_chunks(src, plan, chunk_samples)
                                                : std::vector<MergedChunk>{};
    if (!chunks.empty()) {
        resampler.begin_merged(plan, channels, src.data_window(), clamp);
        flatten_merged(resampler, chunks, src, plain_depths);
    } else {
        flatten_into_input(resampler, channels, src, plain_depths, chunk_samples);
        resampler.filter(plan, clamp);
    }
    resampler.finish_depths({options.empty_depth, options.inverse_depth});
    resampler.download(dst);
    return dst;
}

} // namespace cuda
FPC_NAMESPACE_END
