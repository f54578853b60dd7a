// resample and flatten_filtered on the GPU: resample.h's contract, computed by the CUDA backend.
// Plain C++ header: fpc::resample and fpc::flatten_filtered call these when the backend
// resolves to Backend::Cuda.
#pragma once

#include "cuda/flatten_cuda_pvt.h"
#include "resample_plan_pvt.h"

#include <fpc/config.h>
#include <fpc/deep_image.h>
#include <fpc/flat_image.h>
#include <fpc/flatten.h>

#include <cstdint>
#include <vector>

FPC_NAMESPACE_BEGIN
namespace cuda {

/// fpc::resample of src by `plan` (made from src's windows), on the device: upload, filter
/// (separable kernels in two passes, others as a 2D gather), download. Agrees with the CPU's
/// resample to float rounding. Throws like cuda::flatten for device failures.
FlatImage resample(const FlatImage& src, const fpc::detail::ResamplePlan& plan, bool clamp);

/// fpc::flatten_filtered of src by `plan` (made from src's windows), on the device. Chunks of
/// whole rows (of about `chunk_samples` samples at most; tests pass small ones) are composited
/// by the CUDA flatten (plain z, +inf where a pixel has no depth). Where
/// fpc::detail::merges_by_rows(plan) holds (the merged form: a separable kernel with disjoint
/// footprints), no chunk cuts an output row's footprint, and each chunk's output rows are
/// summed straight from the flatten's output (wy * wx times each composited input pixel);
/// otherwise the chunks are gathered into one device-resident flat image of src's data
/// window, which is then filtered there. Either way `options`' empty_depth and inverse_depth
/// apply to the filtered depths on the device, and only the output comes back. Equals
/// resample(flatten(src)) as resample.h defines it, for every chunk size.
FlatImage flatten_filtered(const DeepImage& src, const fpc::detail::ResamplePlan& plan, bool clamp,
                           const FlattenOptions& options,
                           uint64_t chunk_samples = Flattener::kChunkSamples);

namespace detail {

/// A chunk of flatten_filtered's merged form: input rows [y0, y1] and the output rows
/// [oy0, oy1] computed from them (oy0 > oy1: none), indices into the data windows.
struct MergedChunk {
    int y0, y1;
    int oy0, oy1;
};

/// The chunks of the merged form for src and `plan` (fpc::detail::merges_by_rows holds):
/// whole rows of at most about `chunk_samples` samples (chunk_last_row), a cut moved back to
/// just before an output row's footprint that it would cut, or on to that footprint's end
/// where moving back would leave no row. Output rows go in order to the chunk that holds their
/// footprint, rows that read no input row to whichever chunk reaches them, and the last chunk
/// takes all that remain. Empty when a chunk would exceed one pass of a Flattener (the rows of
/// one footprint hold too many samples).
std::vector<MergedChunk> merged_chunks(const DeepImage& src, const fpc::detail::ResamplePlan& plan,
                                       uint64_t chunk_samples);

} // namespace detail
} // namespace cuda
FPC_NAMESPACE_END
