// flatten_filtered on the GPU: composite on the device, then filter on the device, with no
// round trip to the host in between (cuda/resample_cuda.h).
//
// Every input pixel is composited by the CUDA flatten (fragment-parallel where its schedule
// says so), its result copied device to device into one flat image of the input's data
// window, which the Resampler then filters. For disjoint footprints (a box at a whole shrink
// ratio) that weighted sum over the composited input pixels is the paper's merged form summed
// per input pixel first, not its single segmented sum over all fragments of an output pixel:
// the same value, one extra write and read of a flat pixel per input pixel.
#include "cuda/flatten_cuda_pvt.h"
#include "cuda/resample_cuda.h"
#include "cuda/resample_cuda_pvt.h"

#include <limits>

FPC_NAMESPACE_BEGIN
namespace cuda {

FlatImage flatten_filtered(const DeepImage& src, const fpc::detail::ResamplePlan& plan, bool clamp,
                           const FlattenOptions& options)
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
    const Box2i& dw = src.data_window();
    Resampler& resampler = thread_resampler();
    resampler.reserve_input(channels, dw);
    Flattener& flattener = thread_flattener();
    for (int y = dw.ymin; y <= dw.ymax;) {
        const int y1 = chunk_last_row(src, y);
        flattener.upload(src, y, y1);
        flattener.run(plain_depths);
        const int64_t first = int64_t(y - dw.ymin) * dw.width();
        for (size_t c = 0; c < channels.size(); ++c)
            flattener.copy_output(int(c),
                                  static_cast<uint32_t*>(resampler.input_plane(int(c))) + first);
        y = y1 + 1;
    }
    flattener.synchronize();
    const DepthFinish finish{options.empty_depth, options.inverse_depth};
    resampler.filter(plan, clamp, &finish);
    resampler.download(dst);
    return dst;
}

} // namespace cuda
FPC_NAMESPACE_END
