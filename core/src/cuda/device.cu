#include "cuda/device.h"

#include <cuda_runtime.h>

#include <mutex>

FPC_NAMESPACE_BEGIN
namespace cuda {
namespace {

struct DeviceProbe {
    int count = 0;
    std::string status;
};

const DeviceProbe& probe()
{
    static DeviceProbe result;
    static std::once_flag once;
    std::call_once(once, [] {
        int count = 0;
        const cudaError_t err = cudaGetDeviceCount(&count);
        if (err != cudaSuccess) {
            result.count = 0;
            result.status = cudaGetErrorString(err);
            cudaGetLastError(); // clear the sticky error of a failed probe
            return;
        }
        result.count = count;
        cudaDeviceProp prop{};
        if (count > 0 && cudaGetDeviceProperties(&prop, 0) == cudaSuccess)
            result.status = prop.name;
        else
            result.status = "no CUDA device";
    });
    return result;
}

} // namespace

int usable_device_count() noexcept
{
    try {
        return probe().count;
    } catch (...) {
        return 0;
    }
}

std::string device_status()
{
    return probe().status;
}

size_t max_shared_per_block() noexcept
{
    int device = 0, bytes = 0;
    if (usable_device_count() <= 0 || cudaGetDevice(&device) != cudaSuccess ||
        cudaDeviceGetAttribute(&bytes, cudaDevAttrMaxSharedMemoryPerBlockOptin, device) !=
            cudaSuccess) {
        cudaGetLastError(); // not sticky: clear it
        return 0;
    }
    return size_t(bytes);
}

} // namespace cuda
FPC_NAMESPACE_END
