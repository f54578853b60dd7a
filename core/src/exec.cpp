#include <fpc/error.h>
#include <fpc/exec.h>

#include <string>

#if FPC_HAVE_CUDA
#include "cuda/device.h"
#endif

FPC_NAMESPACE_BEGIN

const char* to_string(Backend backend) noexcept
{
    switch (backend) {
    case Backend::Auto: return "auto";
    case Backend::Cpu: return "cpu";
    case Backend::Cuda: return "cuda";
    }
    return "?";
}

Backend parse_backend(std::string_view word)
{
    if (word == "auto")
        return Backend::Auto;
    if (word == "cpu")
        return Backend::Cpu;
    if (word == "cuda" || word == "gpu")
        return Backend::Cuda;
    throw Error(ErrorCode::InvalidArgument,
                "unknown backend \"" + std::string(word) + "\" (expected cpu, cuda or auto)");
}

bool cuda_available() noexcept
{
#if FPC_HAVE_CUDA
    return cuda::usable_device_count() > 0;
#else
    return false;
#endif
}

Backend resolve_backend(Backend requested)
{
    switch (requested) {
    case Backend::Cpu: return Backend::Cpu;
    case Backend::Auto: return cuda_available() ? Backend::Cuda : Backend::Cpu;
    case Backend::Cuda:
        if (!cuda_available()) {
#if FPC_HAVE_CUDA
            throw Error(ErrorCode::NoDevice,
                        "--backend cuda: no usable CUDA device (" + cuda::device_status() + ")");
#else
            throw Error(ErrorCode::NoDevice,
                        "--backend cuda: this build of fpc has no CUDA backend");
#endif
        }
        return Backend::Cuda;
    }
    return Backend::Cpu;
}

FPC_NAMESPACE_END
