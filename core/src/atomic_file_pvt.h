// fpc::detail::AtomicFile: write a file under a temporary name beside it, then rename it into
// place.
#pragma once

#include <fpc/config.h>

#include <string>

FPC_NAMESPACE_BEGIN
namespace detail {

/// Reserves a temporary file beside `path`, named ".<name>.tmp-<pid>-<n>" in the same folder so
/// that the final rename stays on one file system and is atomic. Write the contents to
/// temp_path(), then call commit(). Destroying the object without a commit (an exception on the
/// way) removes the temporary file, so a failed write leaves no file behind and leaves an
/// existing file at `path` untouched. The new file gets the usual mode for a new file (0666 less
/// the umask), not the mode of the file it replaces. Not thread safe; one object per write.
class AtomicFile {
public:
    /// Creates the empty temporary file. Throws Error(Io) when the folder cannot take it.
    explicit AtomicFile(std::string path);
    ~AtomicFile();
    AtomicFile(const AtomicFile&) = delete;
    AtomicFile& operator=(const AtomicFile&) = delete;

    const std::string& path() const { return m_path; }
    const std::string& temp_path() const { return m_temp; }

    /// Renames the temporary file onto path(). Throws Error(Io) when the rename fails (the
    /// temporary is then removed by the destructor).
    void commit();

private:
    std::string m_path;
    std::string m_temp;
    bool m_committed = false;
};

} // namespace detail
FPC_NAMESPACE_END
