#pragma once
// Progress of a long computation: a bar with an ETA when stderr is a terminal, plain lines at
// most every few seconds otherwise (render-farm logs). Thread-safe: advance() may be called from
// worker threads.
#include <atomic>
#include <chrono>
#include <cstdint>
#include <mutex>
#include <string>

namespace dustdome {

class Progress {
public:
    // total: the number of units of work; quiet: print nothing (tests, --quiet).
    Progress(std::string label, std::uint64_t total, bool quiet = false);
    ~Progress();  // finishes the line if not finished
    Progress(const Progress&) = delete;
    Progress& operator=(const Progress&) = delete;

    void advance(std::uint64_t units = 1);
    // How much of the next unit is done, in [0, 1] (a frame's faces or tiles): counted in the
    // percentage and the ETA, so that a long unit shows progress; advance() clears it.
    void partial(double fraction);
    void finish();

    std::uint64_t done() const { return m_done.load(); }

private:
    void maybePrint();
    void print(bool final);

    std::string m_label;
    std::uint64_t m_total;
    bool m_quiet;
    bool m_tty;
    bool m_finished = false;
    std::atomic<std::uint64_t> m_done{0};
    std::atomic<double> m_partial{0.0};
    std::chrono::steady_clock::time_point m_start;
    std::chrono::steady_clock::time_point m_lastPrint;
    std::mutex m_mutex;
};

}  // namespace dustdome
