#include "dustdome/base/progress.h"

#include <algorithm>
#include <cstdio>
#include <unistd.h>

namespace dustdome {

namespace {
std::string formatSeconds(double s) {
    char buf[32];
    if (s < 60) std::snprintf(buf, sizeof buf, "%.0fs", s);
    else if (s < 3600) std::snprintf(buf, sizeof buf, "%dm%02ds", int(s) / 60, int(s) % 60);
    else std::snprintf(buf, sizeof buf, "%dh%02dm", int(s) / 3600, (int(s) / 60) % 60);
    return buf;
}
}  // namespace

Progress::Progress(std::string label, std::uint64_t total, bool quiet)
    : m_label(std::move(label)), m_total(total == 0 ? 1 : total), m_quiet(quiet),
      m_tty(::isatty(STDERR_FILENO) != 0), m_start(std::chrono::steady_clock::now()),
      m_lastPrint(m_start) {}

Progress::~Progress() {
    if (!m_finished) finish();
}

void Progress::advance(std::uint64_t units) {
    m_done += units;
    m_partial = 0.0;
    maybePrint();
}

void Progress::partial(double fraction) {
    m_partial = std::clamp(fraction, 0.0, 1.0);
    maybePrint();
}

void Progress::maybePrint() {
    if (m_quiet) return;
    const auto now = std::chrono::steady_clock::now();
    // A terminal redraws a few times a second; a log file gets a line every 5 seconds at most.
    const auto interval = m_tty ? std::chrono::milliseconds(100) : std::chrono::milliseconds(5000);
    std::unique_lock lock(m_mutex, std::try_to_lock);
    if (!lock.owns_lock() || now - m_lastPrint < interval) return;
    m_lastPrint = now;
    print(false);
}

void Progress::finish() {
    if (m_finished) return;
    m_finished = true;
    if (m_quiet) return;
    std::lock_guard lock(m_mutex);
    print(true);
}

void Progress::print(bool final) {
    const std::uint64_t done = std::min(m_done.load(), m_total);
    const double partial = done < m_total && !final ? m_partial.load() : 0.0;
    const double fraction = (double(done) + partial) / double(m_total);
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - m_start).count();
    const double eta = fraction > 0 ? elapsed * (1 - fraction) / fraction : 0;
    const std::string timing = final ? "in " + formatSeconds(elapsed)
                                     : "ETA " + formatSeconds(eta);
    if (m_tty) {
        constexpr int width = 30;
        const int filled = int(fraction * width + 0.5);
        std::fprintf(stderr, "\r%s [%s%s] %3.0f%% %s\033[K%s", m_label.c_str(),
                     std::string(std::size_t(filled), '#').c_str(),
                     std::string(std::size_t(width - filled), '.').c_str(), fraction * 100,
                     timing.c_str(), final ? "\n" : "");
    } else {
        std::fprintf(stderr, "%s: %llu/%llu (%.0f%%) %s\n", m_label.c_str(),
                     static_cast<unsigned long long>(done),
                     static_cast<unsigned long long>(m_total), fraction * 100, timing.c_str());
    }
    std::fflush(stderr);
}

}  // namespace dustdome
