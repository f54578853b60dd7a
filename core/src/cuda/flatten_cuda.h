// The CUDA flatten: fpc::flatten's contract (flatten.h), computed on the GPU.
// Plain C++ header: fpc::flatten calls it when the backend resolves to Backend::Cuda.
#pragma once

#include <fpc/config.h>
#include <fpc/deep_image.h>
#include <fpc/flat_image.h>
#include <fpc/flatten.h>

FPC_NAMESPACE_BEGIN
namespace cuda {

/// Flattens src into dst on the current CUDA device, with exactly fpc::flatten's contract (the
/// rules at the top of flatten.h). The band is uploaded in chunks of whole rows; device buffers
/// and workspace belong to the calling thread and are reused by its later calls, so streaming
/// bands through this function allocates only when a band needs more than any before it.
/// Schedules: Pixel (one thread per pixel), Fragment (segmented scans over the band's samples)
/// and Auto (picks per chunk, see GpuSchedulePolicy in flatten_cuda_pvt.h); options.policy is
/// the CPU's and is not used here. Pixels with volume samples or coincident depths take the
/// fragment-parallel general path under every schedule. Results agree with
/// flatten_reference() to |d| <= 1e-5 * max(1, |ref|); they are deterministic for a given
/// input, schedule and chunking. Throws Error(InvalidArgument) when dst does not fit src,
/// Error(MissingChannel) for a colour channel without alpha, Error(NoDevice) without a usable
/// device, Error(OutOfMemory) when a chunk does not fit, and Error(Device) when a CUDA call
/// fails ("op file:line: message").
void flatten(FlatImage& dst, const DeepImage& src, const FlattenOptions& options);

} // namespace cuda
FPC_NAMESPACE_END
