// A temporary file next to an output, renamed onto it once complete: failed writes leave no
// file behind and an existing file unchanged (fpctool's OpenImageIO module; EXR outputs go
// through fpc's own atomic writer).
#pragma once

#include <fpc/config.h>
#include <fpc/error.h>

#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <string>
#include <system_error>

FPC_NAMESPACE_BEGIN
namespace oiio {

/// A temporary file next to the destination, with the same extension (so that a writer chosen
/// by extension accepts it), removed unless commit() renames it onto the destination.
class TemporaryFile {
public:
    explicit TemporaryFile(const std::string& destination) : m_destination(destination)
    {
        // pid and a per-process count: frames written in parallel never share a temporary.
        static std::atomic<unsigned> count{0};
        const std::filesystem::path dest(destination);
        const std::string name = "." + dest.filename().string() + ".fpctool-" +
                                 std::to_string(::getpid()) + "-" + std::to_string(count++) +
                                 dest.extension().string();
        m_path = (dest.parent_path() / name).string();
    }
    ~TemporaryFile()
    {
        if (!m_committed) {
            std::error_code ec;
            std::filesystem::remove(m_path, ec);
        }
    }
    TemporaryFile(const TemporaryFile&) = delete;
    TemporaryFile& operator=(const TemporaryFile&) = delete;

    const std::string& path() const { return m_path; }

    void commit()
    {
        std::error_code ec;
        std::filesystem::rename(m_path, m_destination, ec);
        if (ec)
            throw Error(ErrorCode::Io, "cannot write \"" + m_destination + "\": " + ec.message());
        m_committed = true;
    }

private:
    std::string m_destination;
    std::string m_path;
    bool m_committed = false;
};

} // namespace oiio
FPC_NAMESPACE_END
