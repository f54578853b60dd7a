// CUDA device discovery, callable from plain C++ (no CUDA headers here).
#pragma once

#include <fpc/config.h>

#include <cstddef>
#include <string>

FPC_NAMESPACE_BEGIN
namespace cuda {

/// Number of CUDA devices the runtime can use now; 0 when there is no driver or no device.
/// The first call initialises the runtime; later calls return the cached answer.
int usable_device_count() noexcept;

/// Why usable_device_count() is 0 ("no CUDA-capable device is detected"), or the device name.
std::string device_status();

/// The most shared memory a block of the current device may take (its opt-in limit), in bytes;
/// 0 where there is no usable device.
size_t max_shared_per_block() noexcept;

} // namespace cuda
FPC_NAMESPACE_END
