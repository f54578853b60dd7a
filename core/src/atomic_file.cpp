#include <fpc/atomic_file.h>
#include <fpc/error.h>

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>

FPC_NAMESPACE_BEGIN

namespace {

std::string system_message(int err)
{
    return std::strerror(err);
}

// Creates a new empty file with a name no other writer uses: O_EXCL fails when the name is taken
// (another process, or a leftover of one that was killed), and the next number is tried.
std::string create_unique_temp(const std::string& path)
{
    static std::atomic<unsigned> counter{0};
    const std::filesystem::path target(path);
    const std::string name = target.filename().string();
    if (name.empty() || name == "." || name == "..")
        throw Error(ErrorCode::Io, '"' + path + "\": not a file name");
    const std::filesystem::path folder = target.parent_path();
    const std::string prefix = "." + name + ".tmp-" + std::to_string(::getpid()) + "-";
    const std::string extension = target.extension().string();
    for (int attempt = 0; attempt < 1000; ++attempt) {
        const std::string temp =
            (folder / (prefix + std::to_string(counter++) + extension)).string();
        const int fd = ::open(temp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
        if (fd >= 0) {
            ::close(fd);
            return temp;
        }
        const int err = errno;
        if (err != EEXIST)
            throw Error(ErrorCode::Io, '"' + path + "\": cannot create a temporary file \"" + temp +
                                           "\": " + system_message(err));
    }
    throw Error(ErrorCode::Io, '"' + path + "\": no free temporary file name");
}

} // namespace

AtomicFile::AtomicFile(std::string path)
    : m_path(std::move(path)), m_temp(create_unique_temp(m_path))
{
}

AtomicFile::~AtomicFile()
{
    if (!m_committed)
        std::remove(m_temp.c_str());
}

void AtomicFile::commit()
{
    // rename() replaces an existing file atomically: readers see the old file or the new one.
    if (std::rename(m_temp.c_str(), m_path.c_str()) != 0) {
        const int err = errno;
        throw Error(ErrorCode::Io, '"' + m_path + "\": cannot rename \"" + m_temp +
                                       "\" into place: " + system_message(err));
    }
    m_committed = true;
}

FPC_NAMESPACE_END
