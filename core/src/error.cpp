#include <fpc/error.h>

FPC_NAMESPACE_BEGIN

const char* to_string(ErrorCode code) noexcept
{
    switch (code) {
    case ErrorCode::InvalidArgument: return "invalid argument";
    case ErrorCode::InvalidInput: return "invalid input";
    case ErrorCode::MissingChannel: return "missing channel";
    case ErrorCode::NotDeep: return "not a deep image";
    case ErrorCode::Io: return "i/o error";
    case ErrorCode::Corrupt: return "corrupt file";
    case ErrorCode::OutOfMemory: return "out of memory";
    case ErrorCode::NoDevice: return "no CUDA device";
    case ErrorCode::Device: return "CUDA error";
    }
    return "unknown error";
}

FPC_NAMESPACE_END
