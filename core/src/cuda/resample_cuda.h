// resample and flatten_filtered on the GPU: resample.h's contract, computed by the CUDA backend.
// Plain C++ header: fpc::resample and fpc::flatten_filtered call these when the backend
// resolves to Backend::Cuda.
#pragma once

#include "resample_plan_pvt.h"

#include <fpc/config.h>
#include <fpc/deep_image.h>
#include <fpc/flat_image.h>
#include <fpc/flatten.h>

FPC_NAMESPACE_BEGIN
namespace cuda {

/// fpc::resample of src by `plan` (made from src's windows), on the device: upload, filter
/// (separable kernels in two passes, others as a 2D gather), download. Agrees with the CPU's
/// resample to float rounding. Throws like cuda::flatten for device failures.
FlatImage resample(const FlatImage& src, const fpc::detail::ResamplePlan& plan, bool clamp);

/// fpc::flatten_filtered of src by `plan` (made from src's windows), on the device: every
/// chunk of rows is composited by the CUDA flatten (plain z, +inf where a pixel has no depth)
/// into one device-resident flat image of src's data window, which is then filtered on the
/// device; `options`' empty_depth and inverse_depth apply to the filtered depths there, and
/// only the output comes back. Equals resample(flatten(src)) as resample.h defines it.
FlatImage flatten_filtered(const DeepImage& src, const fpc::detail::ResamplePlan& plan, bool clamp,
                           const FlattenOptions& options);

} // namespace cuda
FPC_NAMESPACE_END
