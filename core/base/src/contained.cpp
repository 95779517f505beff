#include "dustdome/base/contained.h"

#include "dustdome/base/error.h"

#include <fcntl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>
#include <csignal>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <exception>

namespace dustdome {

namespace {

// The caller's address space now (VmSize, /proc/self/statm's first field, in pages).
std::uint64_t addressSpaceBytes() {
    std::FILE* f = std::fopen("/proc/self/statm", "r");
    if (!f) return 0;
    unsigned long long pages = 0;
    const int n = std::fscanf(f, "%llu", &pages);
    std::fclose(f);
    const long page = sysconf(_SC_PAGE_SIZE);
    return n == 1 && page > 0 ? pages * static_cast<std::uint64_t>(page) : 0;
}

#if defined(__SANITIZE_ADDRESS__)
constexpr bool k_addressSanitizer = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
constexpr bool k_addressSanitizer = true;
#else
constexpr bool k_addressSanitizer = false;
#endif
#else
constexpr bool k_addressSanitizer = false;
#endif

}  // namespace

bool writeAll(int fd, const void* data, std::size_t n) {
    const char* p = static_cast<const char*>(data);
    while (n > 0) {
        const ssize_t w = ::write(fd, p, n);
        if (w < 0 && errno == EINTR) continue;
        if (w <= 0) return false;
        p += w;
        n -= static_cast<std::size_t>(w);
    }
    return true;
}

ContainedTask::ContainedTask(const std::function<int(int fd)>& work, std::uint64_t memoryLimitBytes,
                             unsigned cpuSeconds) {
    int fds[2];
    if (::pipe2(fds, O_CLOEXEC) != 0)
        throw Error(std::string("cannot create a pipe for a contained task: ") +
                    std::strerror(errno));
    // Read the limit before fork: the child should not need to open files to set it.
    const std::uint64_t limit =
        memoryLimitBytes == 0 || k_addressSanitizer ? 0 : addressSpaceBytes() + memoryLimitBytes;
    m_pid = ::fork();
    if (m_pid < 0) {
        const int err = errno;
        ::close(fds[0]);
        ::close(fds[1]);
        throw Error(std::string("cannot start a contained task: ") + std::strerror(err));
    }
    if (m_pid == 0) {
        ::close(fds[0]);
        std::signal(SIGINT, SIG_IGN);
        // A reader that stops reading must not leave the child blocked, nor kill it silently.
        std::signal(SIGPIPE, SIG_IGN);
        if (limit > 0) {
            const rlimit rl{limit, limit};
            ::setrlimit(RLIMIT_AS, &rl);
        }
        if (cpuSeconds > 0) {
            // The soft limit sends SIGXCPU, which ends the child (its default action).
            const rlimit rl{cpuSeconds, cpuSeconds + 1};
            ::setrlimit(RLIMIT_CPU, &rl);
        }
        int status = 125;
        try {
            status = work(fds[1]);
        } catch (...) {
            status = 124;  // the work is to report its own errors through the pipe
        }
        ::_exit(status);
    }
    ::close(fds[1]);
    m_fd = fds[0];
    // Larger pipe buffers halve the context switches of a bulk transfer (Linux's default is
    // 64 KiB); failure leaves the default.
    ::fcntl(m_fd, F_SETPIPE_SZ, 1 << 20);
}

ContainedTask::~ContainedTask() {
    if (m_fd >= 0) ::close(m_fd);
    if (m_pid > 0) {
        ::kill(m_pid, SIGKILL);
        int status = 0;
        while (::waitpid(m_pid, &status, 0) < 0 && errno == EINTR) {
        }
    }
}

bool ContainedTask::read(void* out, std::size_t n) {
    char* p = static_cast<char*>(out);
    while (n > 0) {
        const ssize_t r = ::read(m_fd, p, n);
        if (r < 0 && errno == EINTR) continue;
        if (r <= 0) return false;
        p += r;
        n -= static_cast<std::size_t>(r);
    }
    return true;
}

std::string ContainedTask::wait() {
    if (m_fd >= 0) {
        ::close(m_fd);  // a child still writing gets EPIPE and ends
        m_fd = -1;
    }
    int status = 0;
    pid_t r;
    while ((r = ::waitpid(m_pid, &status, 0)) < 0 && errno == EINTR) {
    }
    m_pid = -1;
    if (r < 0) return std::string("could not be waited for: ") + std::strerror(errno);
    if (WIFEXITED(status))
        return WEXITSTATUS(status) == 0
                   ? std::string()
                   : "exited with status " + std::to_string(WEXITSTATUS(status));
    if (WIFSIGNALED(status)) {
        const int sig = WTERMSIG(status);
        const char* name = strsignal(sig);
        return "was killed by signal " + std::to_string(sig) +
               (name ? " (" + std::string(name) + ")" : "");
    }
    return "ended abnormally";
}

}  // namespace dustdome
