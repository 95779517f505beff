#pragma once
// Output that never appears half-written under its final name: write to a temporary file in the
// same directory, then rename(2), which POSIX makes atomic within one file system. A killed
// process leaves at most a temporary "<name>.tmp-<pid>-<n>" behind, never a truncated frame.
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

namespace dustdome {

class AtomicFile {
public:
    explicit AtomicFile(std::filesystem::path finalPath);
    ~AtomicFile();  // removes the temporary file unless commit() succeeded
    AtomicFile(const AtomicFile&) = delete;
    AtomicFile& operator=(const AtomicFile&) = delete;

    // Where to write. The directory of the final path is created if missing.
    const std::filesystem::path& tempPath() const { return m_temp; }
    const std::filesystem::path& finalPath() const { return m_final; }

    // fsyncs the temporary file and renames it onto the final path. Throws dustdome::Error.
    void commit();

private:
    std::filesystem::path m_final;
    std::filesystem::path m_temp;
    bool m_committed = false;
};

// Writes bytes to path atomically. Throws dustdome::Error naming the path on failure.
void writeFileAtomically(const std::filesystem::path& path, std::string_view bytes);

// The most readFile reads unless told otherwise.
inline constexpr std::uint64_t k_readFileLimit = std::uint64_t{1} << 30;

// Reads a whole regular file of at most `maxBytes`. Anything else is refused before a byte is read,
// with dustdome::Error naming the path: a FIFO (which would block), a device such as /dev/zero
// (endless), a directory, a file larger than maxBytes. Symbolic links are followed to what they
// name, which must be a regular file too.
std::string readFile(const std::filesystem::path& path, std::uint64_t maxBytes = k_readFileLimit);

// The final name of an AtomicFile temporary, "frame.0001.exr" for "frame.0001.exr.tmp-4242-7";
// nothing for any other file name. `pid` receives the process that wrote it.
std::optional<std::string> atomicTemporaryTarget(std::string_view fileName, long* pid = nullptr);

// An exclusive flock(2) on a lock file, held for the object's lifetime. flock locks belong to the
// open file description, so two objects in one process exclude each other as two processes do.
// Linux's NFS client maps flock to NFS byte-range locks; file systems that refuse locks (ENOLCK,
// ENOSYS, EOPNOTSUPP) give no lock: held() is false and unsupported() true.
class FileLock {
public:
    // Waits up to `timeout` for the lock (0: one try).
    FileLock(const std::filesystem::path& lockPath, std::chrono::milliseconds timeout);
    ~FileLock();
    FileLock(const FileLock&) = delete;
    FileLock& operator=(const FileLock&) = delete;

    bool held() const { return m_held; }
    bool waited() const { return m_waited; }            // someone else held it at first
    bool unsupported() const { return m_unsupported; }  // no locks on this file system
    int fd() const { return m_fd; }                     // the open lock file while held

private:
    int m_fd = -1;
    bool m_held = false;
    bool m_waited = false;
    bool m_unsupported = false;
};

}  // namespace dustdome
