// The device-resident resample behind cuda::resample and cuda::flatten_filtered. Plain C++ (no
// CUDA types): host entry -> this class -> kernels (resample_cuda.cu).
#pragma once

#include "resample_plan_pvt.h"

#include <fpc/box.h>
#include <fpc/channel.h>
#include <fpc/config.h>
#include <fpc/flat_image.h>

#include <memory>
#include <vector>

FPC_NAMESPACE_BEGIN
namespace cuda {

/// flatten_filtered's last step on the filtered depths (flatten.h): +inf (no depth) becomes
/// empty_depth, then 1/z when inverse_depth.
struct DepthFinish {
    float empty_depth;
    bool inverse_depth;
};

/// Device buffers, a stream and the plan's tables, kept across calls. Not thread safe: one per
/// thread (thread_resampler()).
class Resampler {
public:
    Resampler();
    ~Resampler();
    Resampler(const Resampler&) = delete;
    Resampler& operator=(const Resampler&) = delete;

    /// Makes room on the device for an input image with these channels over this data window:
    /// plane c (input_plane(c)) holds the window's pixels row after row, 4 bytes each (float
    /// or UINT). Earlier input is lost.
    void reserve_input(const std::vector<Channel>& channels, const Box2i& data_window);
    /// Device pointer of plane `channel` of the input.
    void* input_plane(int channel);
    /// reserve_input for src, then its planes copied to the device.
    void upload(const FlatImage& src);
    /// Filters the input by `plan` (made from the input's windows; resample.h's rules) into an
    /// output on the device with the plan's data window and the input's channels; with
    /// `finish`, Z and ZBack get the fill and 1/z after the filter. Returns with the work
    /// issued on this Resampler's stream.
    void filter(const fpc::detail::ResamplePlan& plan, bool clamp,
                const DepthFinish* finish = nullptr);
    /// Copies the last filter()'s output into dst (the plan's windows, the input's channels)
    /// and waits for it.
    void download(FlatImage& dst);
    /// Waits for all work issued on this Resampler's stream.
    void synchronize();

private:
    struct Impl;
    std::unique_ptr<Impl> m_impl;
};

/// The calling thread's Resampler.
Resampler& thread_resampler();

} // namespace cuda
FPC_NAMESPACE_END
