// One check macro for every CUDA runtime call and kernel launch of the CUDA backend.
// A failure throws fpc::Error(ErrorCode::Device, "op file:line: cuda message"); a failed
// allocation throws Error(ErrorCode::OutOfMemory) with the same shape.
#pragma once

#include <fpc/config.h>

#include <cuda_runtime.h>

#include <cstddef>

FPC_NAMESPACE_BEGIN
namespace cuda {
namespace detail {

[[noreturn]] void throw_cuda_error(cudaError_t err, const char* op, const char* file, int line);

/// cudaMalloc that throws Error(OutOfMemory) naming the size when the device is full.
void* device_alloc(size_t bytes, const char* what, const char* file, int line);

} // namespace detail
} // namespace cuda
FPC_NAMESPACE_END

/// Checks a CUDA runtime call; `op` names it in the message.
#define FPC_CUDA_CHECK_OP(call, op)                                                                \
    do {                                                                                           \
        const cudaError_t fpc_cuda_err_ = (call);                                                  \
        if (fpc_cuda_err_ != cudaSuccess)                                                          \
            ::fpc::cuda::detail::throw_cuda_error(fpc_cuda_err_, op, __FILE__, __LINE__);          \
    } while (0)

/// Checks a CUDA runtime call, naming the call itself.
#define FPC_CUDA_CHECK(call) FPC_CUDA_CHECK_OP(call, #call)

/// Checks the launch of the kernel just issued (configuration errors; faults surface at the
/// next synchronising call).
#define FPC_CUDA_CHECK_LAUNCH(kernel) FPC_CUDA_CHECK_OP(cudaGetLastError(), "launch " #kernel)
