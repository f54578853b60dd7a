// fpc::Error: the one exception type of the C++ API.
#pragma once

#include <fpc/config.h>

#include <stdexcept>
#include <string>

FPC_NAMESPACE_BEGIN

/// What kind of failure an Error reports; the C ABI maps these to status codes.
enum class ErrorCode {
    InvalidArgument, ///< a caller passed options or images that cannot work together
    InvalidInput,    ///< sample data breaks SPEC.md section 7 (NaN, alpha outside [0,1], ...)
    MissingChannel,  ///< an operation needs a channel (alpha, Z) the image does not have
    NotDeep,         ///< a flat image was given where a deep one is required
    Io,              ///< a file could not be opened, read or written
    Corrupt,         ///< a file is truncated or its contents are inconsistent
    OutOfMemory,     ///< sample counts that do not fit in memory
    NoDevice,        ///< the CUDA backend was asked for and no usable GPU exists
    Device,          ///< a CUDA call failed
};

/// Printable name of a code ("invalid input").
const char* to_string(ErrorCode code) noexcept;

/// The exception every fpc function throws. The message is one line and names the file, part,
/// pixel, sample and channel that are relevant, with names in quotes.
class Error : public std::runtime_error {
public:
    Error(ErrorCode code, const std::string& message) : std::runtime_error(message), m_code(code) {}
    ErrorCode code() const noexcept { return m_code; }

private:
    ErrorCode m_code;
};

FPC_NAMESPACE_END
