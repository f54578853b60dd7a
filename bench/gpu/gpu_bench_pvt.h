// Device-side helpers of fpc_gpu_bench (implemented in sort_bench.cu; plain C++ interface).
#pragma once

#include <fpc/deep_image.h>

#include <string>

namespace fpc_bench {

/// Device-to-device copy bandwidth in bytes per second, counting bytes read plus bytes written
/// (cudaMemcpyAsync of `bytes` between two device buffers, median of several, CUDA events).
double copy_bandwidth(size_t bytes);

/// Name of device 0 and its driver version.
std::string device_description();

/// Milliseconds (median of `reps`, CUDA events, data on the device) to sort every pixel of
/// `image` with n >= 2 samples by Z: the backend's binned sort, CUB's segmented sort on 64- and
/// 32-bit keys, and one global radix sort on (pixel, Z). `ok` says the binned sort was right.
struct SortTimes {
    double binned_ms = 0.0;
    double cub_segmented64_ms = 0.0;
    double cub_segmented32_ms = 0.0;
    double global_radix_ms = 0.0;
    bool binned_ok = false;
};
SortTimes time_sorts(const fpc::DeepImage& image, int reps);

} // namespace fpc_bench
