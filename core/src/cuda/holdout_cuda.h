// The CUDA holdout: fpc::deep_holdout's contract (holdout.h), computed on the GPU. Plain C++
// header: fpc::deep_holdout calls it when Exec::backend is Backend::Cuda.
#pragma once

#include "cuda/tidy_cuda.h"
#include "holdout_layout_pvt.h"

#include <fpc/config.h>
#include <fpc/deep_image.h>

#include <cstdint>

FPC_NAMESPACE_BEGIN
namespace cuda {

/// deep_holdout(image, holdout) on the current CUDA device, with exactly its contract (same
/// samples, ids and state; values to double rounding before the float store). `layout` is
/// make_holdout_layout(image, holdout). The held-out pixels (those where the holdout has a
/// visible sample) are swept on the GPU in chunks of rows of about `chunk_samples` main and
/// holdout samples; the others are copied. Throws as cuda::tidy does.
DeepImage deep_holdout(const DeepImage& image, const DeepImage& holdout,
                       const ::fpc::detail::HoldoutLayout& layout,
                       uint64_t chunk_samples = kTidyChunkSamples);

} // namespace cuda
FPC_NAMESPACE_END
