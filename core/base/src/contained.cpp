#include "dustdome/base/contained.h"

#include "dustdome/base/error.h"

#include <fcntl.h>
#include <sys/resource.h>
#include <sys/time.h>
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

// Moves all n bytes with `io` (read or write), retrying after EINTR and short transfers; false
// at an error or the end of the pipe.
template <class Io>
bool whole(Io io, int fd, char* p, std::size_t n) {
    while (n > 0) {
        const ssize_t r = io(fd, p, n);
        if (r < 0 && errno == EINTR) continue;
        if (r <= 0) return false;
        p += r;
        n -= static_cast<std::size_t>(r);
    }
    return true;
}

bool writeAll(int fd, const void* data, std::size_t n) {
    return whole([](int f, char* p, std::size_t k) { return ::write(f, p, k); }, fd,
                 const_cast<char*>(static_cast<const char*>(data)), n);
}

void setContainedCpuLimit(double seconds) {
    // ITIMER_PROF counts the process's CPU time (user and system) to the microsecond, which
    // RLIMIT_CPU's whole seconds cannot; SIGPROF's default action ends the process.
    itimerval t{};
    t.it_value.tv_sec = static_cast<time_t>(seconds);
    t.it_value.tv_usec = static_cast<suseconds_t>((seconds - double(t.it_value.tv_sec)) * 1e6);
    ::setitimer(ITIMER_PROF, &t, nullptr);
}

ContainedTask::ContainedTask(const std::function<int(int fd)>& work, std::uint64_t memoryLimitBytes,
                             double cpuSeconds, bool silent) {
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
        if (silent) {
            const int null = ::open("/dev/null", O_WRONLY | O_CLOEXEC);
            if (null >= 0) ::dup2(null, 2);
        }
        if (limit > 0) {
            const rlimit rl{limit, limit};
            ::setrlimit(RLIMIT_AS, &rl);
        }
        std::signal(SIGPROF, SIG_DFL);
        if (cpuSeconds > 0) setContainedCpuLimit(cpuSeconds);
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
    return whole([](int f, char* p, std::size_t k) { return ::read(f, p, k); }, m_fd,
                 static_cast<char*>(out), n);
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
        const int sig = m_signal = WTERMSIG(status);
        const char* name = strsignal(sig);
        return "was killed by signal " + std::to_string(sig) +
               (name ? " (" + std::string(name) + ")" : "");
    }
    return "ended abnormally";
}

}  // namespace dustdome
