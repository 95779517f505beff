#pragma once
// Work that may crash, run where a crash cannot take the process with it (issue 18: a VDB file
// with 22 bytes cut corrupted the heap inside OpenVDB's own reader, which no check before the
// call can rule out). ContainedTask forks; the child runs the work and sends its result through
// a pipe; the parent reads it and learns how the child ended. A child killed by a signal is an
// error the caller reports with the input's name, instead of a dead render.
//
// The child is a fork of the caller, so it must do only what is safe after fork() in a process
// with threads: no TBB or OpenMP parallelism, no GL, no locks another thread may hold. It ends
// with _exit, running no destructors or atexit handlers of the parent's objects.
#include <sys/types.h>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>

namespace dustdome {

class ContainedTask {
public:
    // Starts `work(fd)` in a child process; `fd` is the write end of the pipe, and work's return
    // value is the child's exit status. `memoryLimitBytes` (0: none) caps the child's address
    // space above what it starts with (setrlimit RLIMIT_AS), so that input that unpacks into
    // too much memory fails with bad_alloc in the child; it is not applied under
    // AddressSanitizer, whose shadow memory needs the address space. `cpuSeconds` (0: none)
    // caps its CPU time (ITIMER_PROF: SIGPROF ends a child that loops; the work may move the
    // limit with setContainedCpuLimit once it knows how much it has to do). SIGINT is ignored in
    // the child: a Ctrl-C stops the caller after its current work, as without the child. `silent`:
    // the child's stderr goes to /dev/null (a corrupt input's "malloc(): invalid size" from glibc
    // says nothing the caller's error does not).
    ContainedTask(const std::function<int(int fd)>& work, std::uint64_t memoryLimitBytes,
                  double cpuSeconds = 0, bool silent = false);
    ~ContainedTask();  // kills and reaps a child that is still running
    ContainedTask(const ContainedTask&) = delete;
    ContainedTask& operator=(const ContainedTask&) = delete;

    // Reads exactly n bytes of the child's output; false when the pipe ends first.
    bool read(void* out, std::size_t n);
    // Waits for the child to end: "" when it exited with status 0, else how it ended
    // ("exited with status 3", "was killed by signal 11 (Segmentation fault)").
    std::string wait();
    // After wait(): the signal that ended the child, or 0.
    int signal() const { return m_signal; }

private:
    pid_t m_pid = -1;
    int m_fd = -1;
    int m_signal = 0;
};

// Inside a contained task's work: ends the child once it has used `seconds` more CPU time from
// now (0: no limit).
void setContainedCpuLimit(double seconds);

// Writes all n bytes to fd (retrying after EINTR and short writes); false on an error.
bool writeAll(int fd, const void* data, std::size_t n);

}  // namespace dustdome
