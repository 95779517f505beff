#include "dustdome/base/atomic_file.h"

#include "dustdome/base/error.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <charconv>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <thread>

namespace dustdome {
namespace fs = std::filesystem;

namespace {
std::atomic<unsigned> g_counter{0};

std::string errnoText() { return std::strerror(errno); }
}  // namespace

AtomicFile::AtomicFile(fs::path finalPath) : m_final(std::move(finalPath)) {
    const fs::path dir = m_final.parent_path();
    if (!dir.empty()) {
        std::error_code ec;
        fs::create_directories(dir, ec);
        if (ec) throw Error("cannot create directory '" + dir.string() + "': " + ec.message());
    }
    m_temp = m_final;
    m_temp += ".tmp-" + std::to_string(::getpid()) + "-" + std::to_string(g_counter++);
}

AtomicFile::~AtomicFile() {
    if (!m_committed) {
        std::error_code ec;
        fs::remove(m_temp, ec);
    }
}

void AtomicFile::commit() {
    // fsync before rename: otherwise a crash after the rename can expose an empty file.
    const int fd = ::open(m_temp.c_str(), O_RDONLY);
    if (fd < 0) throw Error("cannot open '" + m_temp.string() + "' to commit it: " + errnoText());
    ::fsync(fd);
    ::close(fd);
    if (std::rename(m_temp.c_str(), m_final.c_str()) != 0)
        throw Error("cannot rename '" + m_temp.string() + "' to '" + m_final.string() +
                    "': " + errnoText());
    m_committed = true;
}

void writeFileAtomically(const fs::path& path, std::string_view bytes) {
    AtomicFile file(path);
    {
        std::ofstream out(file.tempPath(), std::ios::binary);
        if (!out) throw Error("cannot write '" + file.tempPath().string() + "': " + errnoText());
        out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
        out.flush();
        if (!out) throw Error("write to '" + file.tempPath().string() + "' failed: " + errnoText());
    }
    file.commit();
}

namespace {
std::string kindOf(mode_t mode) {
    if (S_ISDIR(mode)) return "a directory";
    if (S_ISFIFO(mode)) return "a FIFO";
    if (S_ISCHR(mode)) return "a character device";
    if (S_ISBLK(mode)) return "a block device";
    if (S_ISSOCK(mode)) return "a socket";
    return "not a regular file";
}
}  // namespace

std::string readFile(const fs::path& path, std::uint64_t maxBytes) {
    // O_NONBLOCK: opening a FIFO for reading would otherwise wait for a writer forever. It has no
    // effect on regular files, the only kind read below.
    const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) throw Error("cannot read '" + path.string() + "': " + errnoText());
    struct Closer {
        int fd;
        ~Closer() { ::close(fd); }
    } closer{fd};
    struct stat st {};
    if (::fstat(fd, &st) != 0) throw Error("cannot read '" + path.string() + "': " + errnoText());
    if (!S_ISREG(st.st_mode))
        throw Error("cannot read '" + path.string() + "': it is " + kindOf(st.st_mode) +
                    ", not a regular file");
    const auto size = static_cast<std::uint64_t>(st.st_size);
    if (size > maxBytes)
        throw Error("cannot read '" + path.string() + "': it is " + std::to_string(size) +
                    " bytes, more than the " + std::to_string(maxBytes) + " allowed here");
    std::string out(static_cast<std::size_t>(size), '\0');
    std::size_t done = 0;
    while (done < out.size()) {
        const ssize_t n = ::read(fd, out.data() + done, out.size() - done);
        if (n < 0 && errno == EINTR) continue;
        if (n < 0) throw Error("error reading '" + path.string() + "': " + errnoText());
        if (n == 0) break;  // shrank while being read: return what is there
        done += static_cast<std::size_t>(n);
    }
    out.resize(done);
    return out;
}

std::optional<std::string> atomicTemporaryTarget(std::string_view name, long* pid) {
    // "<final>.tmp-<pid>-<n>", as AtomicFile names its temporaries.
    const std::size_t tmp = name.rfind(".tmp-");
    if (tmp == std::string_view::npos || tmp == 0) return std::nullopt;
    const std::string_view rest = name.substr(tmp + 5);
    const std::size_t dash = rest.find('-');
    if (dash == std::string_view::npos || dash == 0 || dash + 1 == rest.size()) return std::nullopt;
    const auto digits = [](std::string_view s) {
        return std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; });
    };
    if (!digits(rest.substr(0, dash)) || !digits(rest.substr(dash + 1))) return std::nullopt;
    if (pid) {
        long v = 0;
        const auto [p, ec] = std::from_chars(rest.data(), rest.data() + dash, v);
        *pid = ec == std::errc() ? v : -1;
    }
    return std::string(name.substr(0, tmp));
}

FileLock::FileLock(const fs::path& lockPath, std::chrono::milliseconds timeout) {
    std::error_code ec;
    if (lockPath.has_parent_path()) fs::create_directories(lockPath.parent_path(), ec);
    m_fd = ::open(lockPath.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0666);
    if (m_fd < 0) return;
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    auto pause = std::chrono::milliseconds(5);
    for (;;) {
        if (::flock(m_fd, LOCK_EX | LOCK_NB) == 0) {
            m_held = true;
            return;
        }
        if (errno != EWOULDBLOCK && errno != EINTR) {
            m_unsupported = true;  // no locks on this file system
            break;
        }
        m_waited = true;
        if (std::chrono::steady_clock::now() >= deadline) break;
        std::this_thread::sleep_for(pause);
        pause = std::min(pause * 2, std::chrono::milliseconds(200));
    }
    ::close(m_fd);
    m_fd = -1;
}

FileLock::~FileLock() {
    if (m_fd >= 0) ::close(m_fd);  // closing the last descriptor releases the lock
}

}  // namespace dustdome
