// The CUDA tidy: fpc::tidy's contract (tidy.h), computed on the GPU. Plain C++ header:
// fpc::tidy calls it when Exec::backend is Backend::Cuda.
#pragma once

#include "tidy_layout_pvt.h"

#include <fpc/config.h>
#include <fpc/deep_image.h>
#include <fpc/tidy.h>

#include <cstdint>

FPC_NAMESPACE_BEGIN
namespace cuda {

/// Samples per upload of cuda::tidy: bands are cut into chunks of whole rows of about this many
/// samples (device memory: about 150 bytes per sample and 24 per part of a split volume).
constexpr uint64_t kTidyChunkSamples = uint64_t(1) << 24;

/// tidy(src, options) on the current CUDA device, with exactly fpc::tidy's contract: same
/// pieces, same ids, same pruning; values agree with the CPU tidy to double rounding before the
/// float store. `layout` is make_tidy_layout(src); options were checked by the caller. Rows are
/// uploaded in chunks of about `chunk_samples` samples (tests use small ones). Throws
/// Error(NoDevice) without a usable device, Error(OutOfMemory) when a chunk does not fit and
/// Error(Device) when a CUDA call fails.
DeepImage tidy(const DeepImage& src, const ::fpc::detail::TidyLayout& layout,
               const TidyOptions& options, uint64_t chunk_samples = kTidyChunkSamples);

} // namespace cuda
FPC_NAMESPACE_END
