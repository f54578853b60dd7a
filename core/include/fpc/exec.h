// fpc::Exec: how an operation runs (backend, threads). Every op takes one as its last argument.
#pragma once

#include <fpc/config.h>

#include <string_view>

FPC_NAMESPACE_BEGIN

/// Which implementation runs an operation.
enum class Backend {
    Auto, ///< CUDA when a usable device exists and fpc was built with CUDA, else CPU
    Cpu,  ///< oneTBB
    Cuda, ///< CUDA; Error(NoDevice) when no device is usable
};
const char* to_string(Backend backend) noexcept;
/// Parses "auto", "cpu" or "cuda"; throws Error(InvalidArgument) naming the bad word.
Backend parse_backend(std::string_view word);

/// Execution settings shared by all operations.
struct Exec {
    Backend backend = Backend::Auto;
    int threads = 0; ///< CPU threads; 0 = one per core
};

/// Whether fpc was built with CUDA and a CUDA device can be used now.
bool cuda_available() noexcept;

/// The backend that `requested` resolves to on this machine (Auto -> Cuda or Cpu). Throws
/// Error(NoDevice) for Cuda when cuda_available() is false.
Backend resolve_backend(Backend requested);

FPC_NAMESPACE_END
