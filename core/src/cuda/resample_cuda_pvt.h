// The device-resident resample behind cuda::resample and cuda::flatten_filtered. Plain C++ (no
// CUDA types): host entry -> this class -> kernels (resample_cuda.cu).
#pragma once

#include "resample_plan_pvt.h"

#include <fpc/box.h>
#include <fpc/channel.h>
#include <fpc/config.h>
#include <fpc/flat_image.h>

#include <cstdint>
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
    /// output on the device with the plan's data window and the input's channels. Returns with
    /// the work issued on this Resampler's stream.
    void filter(const fpc::detail::ResamplePlan& plan, bool clamp);

    /// flatten_filtered's merged form (resample.h), chunk by chunk of composited input rows,
    /// with no flat image of the input. begin_merged uploads the tables of `plan` (separable,
    /// fpc::detail::merges_by_rows; made from the input's windows, `input_data` its data
    /// window) and makes room for an output with the plan's data window and `channels` (the
    /// composited planes': flatten_channels order). Earlier input (reserve_input) is lost.
    /// Throws Error(InvalidArgument) for a non-separable plan.
    void begin_merged(const fpc::detail::ResamplePlan& plan, const std::vector<Channel>& channels,
                      const Box2i& input_data, bool clamp);
    /// Computes output rows [oy0, oy1] (indices into the output's data window) of the merged
    /// form from one chunk of composited input rows: plane c of the chunk at chunk_planes +
    /// c * plane_stride (Flattener::output_planes), its first row being input row `first_row`
    /// (an index into the input's data window). Every tap of those output rows with a non-zero
    /// weight must read a row of the chunk. One thread per output pixel sums wy * wx (float)
    /// times each input pixel's composited values in double, y taps then x taps (the order of
    /// cpu/flatten_filtered.cpp), and picks Z, ZBack and ids (and the clamp ranges) as
    /// filter() does. Issued on this Resampler's stream: the chunk must be written before
    /// (Flattener::synchronize()) and kept until synchronize().
    void merge_rows(const uint32_t* chunk_planes, int64_t plane_stride, int first_row, int oy0,
                    int oy1);

    /// Z and ZBack of the last output (filter() or the merged form) get `finish`. Issued on
    /// this Resampler's stream.
    void finish_depths(const DepthFinish& finish);
    /// Copies the last output (filter() or the merged form) into dst (the plan's windows, the
    /// output's channels) and waits for it.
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
