#include "dustdome/farm/frame_set.h"

#include "dustdome/base/check.h"

#include <algorithm>

namespace dustdome::farm {

FrameSet FrameSet::range(std::int64_t first, std::int64_t last) {
    DD_CHECK(first <= last);
    FrameSet s;
    s.m_runs.push_back({first, last});
    return s;
}

FrameSet FrameSet::of(std::vector<std::int64_t> frames) {
    std::sort(frames.begin(), frames.end());
    FrameSet s;
    for (std::int64_t f : frames) s.add(f);
    return s;
}

void FrameSet::add(std::int64_t frame) {
    if (!m_runs.empty() && frame <= m_runs.back().last) return;  // duplicate
    if (!m_runs.empty() && frame == m_runs.back().last + 1)
        m_runs.back().last = frame;
    else
        m_runs.push_back({frame, frame});
}

std::int64_t FrameSet::count() const {
    std::int64_t n = 0;
    for (const FrameRun& r : m_runs) n += r.count();
    return n;
}

bool FrameSet::contains(std::int64_t frame) const {
    const auto it = std::upper_bound(m_runs.begin(), m_runs.end(), frame,
                                     [](std::int64_t f, const FrameRun& r) { return f < r.first; });
    return it != m_runs.begin() && frame <= std::prev(it)->last;
}

std::vector<std::int64_t> FrameSet::frames() const {
    std::vector<std::int64_t> out;
    out.reserve(std::size_t(count()));
    for (const FrameRun& r : m_runs)
        for (std::int64_t f = r.first; f <= r.last; ++f) out.push_back(f);
    return out;
}

FrameSet FrameSet::intersect(const FrameSet& other) const {
    FrameSet s;
    std::size_t i = 0, j = 0;
    while (i < m_runs.size() && j < other.m_runs.size()) {
        const FrameRun& a = m_runs[i];
        const FrameRun& b = other.m_runs[j];
        const std::int64_t lo = std::max(a.first, b.first), hi = std::min(a.last, b.last);
        if (lo <= hi) s.m_runs.push_back({lo, hi});
        if (a.last < b.last)
            ++i;
        else
            ++j;
    }
    return s;
}

std::string FrameSet::str() const {
    std::string out;
    for (const FrameRun& r : m_runs) {
        if (!out.empty()) out += ',';
        out += std::to_string(r.first);
        if (r.last != r.first) out += '-' + std::to_string(r.last);
    }
    return out;
}

std::vector<FrameSet> FrameSet::chunks(std::int64_t framesPerChunk) const {
    DD_CHECK(framesPerChunk >= 1);
    std::vector<FrameSet> out;
    FrameSet current;
    std::int64_t inCurrent = 0;
    for (FrameRun r : m_runs) {
        while (r.first <= r.last) {
            const std::int64_t take = std::min(r.count(), framesPerChunk - inCurrent);
            current.m_runs.push_back({r.first, r.first + take - 1});
            inCurrent += take;
            r.first += take;
            if (inCurrent == framesPerChunk) {
                out.push_back(std::move(current));
                current = FrameSet();
                inCurrent = 0;
            }
        }
    }
    if (inCurrent > 0) out.push_back(std::move(current));
    return out;
}

}  // namespace dustdome::farm
