#include "dustdome/preview/playback.h"

#include <algorithm>
#include <cmath>

namespace dustdome::preview {

Playback::Playback(std::int64_t firstFrame, std::int64_t lastFrame, double fps)
    : m_first(firstFrame),
      m_last(std::max(firstFrame, lastFrame)),
      m_fps(fps),
      m_frame(firstFrame),
      m_in(m_first),
      m_out(m_last) {}

void Playback::setRange(std::int64_t firstFrame, std::int64_t lastFrame, double fps) {
    const bool wholeRange = m_in == m_first && m_out == m_last;
    m_first = firstFrame;
    m_last = std::max(firstFrame, lastFrame);
    m_fps = fps;
    if (wholeRange) {
        m_in = m_first;
        m_out = m_last;
    }
    m_in = clampFrame(m_in);
    m_out = clampFrame(m_out);
    m_frame = clampFrame(m_frame);
}

std::int64_t Playback::clampFrame(std::int64_t f) const {
    return std::clamp(f, m_first, m_last);
}

void Playback::setPlaying(bool playing) {
    m_playing = playing;
    m_accumulated = 0.0;
}

void Playback::scrub(std::int64_t frame) {
    m_frame = clampFrame(frame);
    m_accumulated = 0.0;
}

void Playback::step(int direction) {
    const std::int64_t span = m_out - m_in + 1;
    if (m_frame < m_in || m_frame > m_out) {
        m_frame = clampFrame(m_frame + direction);
        return;
    }
    m_frame = m_in + ((m_frame - m_in + direction) % span + span) % span;
}

bool Playback::advance(double seconds) {
    if (!m_playing || !(seconds > 0.0)) return false;
    m_accumulated += seconds;
    const auto frames = std::int64_t(std::floor(m_accumulated * m_fps));
    if (frames == 0) return false;
    m_accumulated -= double(frames) / m_fps;
    const std::int64_t before = m_frame;
    if (m_frame < m_in || m_frame > m_out) m_frame = m_in;
    const std::int64_t span = m_out - m_in + 1;
    m_frame = m_in + (m_frame - m_in + frames) % span;
    return m_frame != before;
}

void Playback::jumpToKey(int direction, const std::vector<std::int64_t>& keys) {
    if (direction > 0) {
        const auto it = std::upper_bound(keys.begin(), keys.end(), m_frame);
        if (it != keys.end()) scrub(*it);
    } else {
        const auto it = std::lower_bound(keys.begin(), keys.end(), m_frame);
        if (it != keys.begin()) scrub(*(it - 1));
    }
}

void Playback::setLoopIn(std::int64_t frame) {
    m_in = clampFrame(frame);
    if (m_in > m_out) std::swap(m_in, m_out);
}

void Playback::setLoopOut(std::int64_t frame) {
    m_out = clampFrame(frame);
    if (m_in > m_out) std::swap(m_in, m_out);
}

void Playback::clearLoop() {
    m_in = m_first;
    m_out = m_last;
}

}  // namespace dustdome::preview
