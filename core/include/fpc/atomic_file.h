// fpc::AtomicFile: write a file under a temporary name beside it, then rename it into place.
#pragma once

#include <fpc/config.h>

#include <string>

FPC_NAMESPACE_BEGIN

/// Reserves a temporary file beside `path`, named ".<name>.tmp-<pid>-<n><extension>" in the same
/// folder so that the final rename stays on one file system and is atomic, and so that a writer
/// choosing its format by extension (OpenImageIO's) picks the one `path` asks for. The name is
/// created exclusively: no other writer, thread or process (in another PID namespace too),
/// gets it. Write the contents to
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

FPC_NAMESPACE_END
