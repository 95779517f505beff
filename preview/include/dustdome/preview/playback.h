#pragma once
// The preview's transport: the current frame, play and pause, stepping, jumping between keys and
// a loop range, as a DCC timeline has them. Playback runs at the show's fps in wall-clock time,
// dropping frames when rendering is slower, and loops over the range [in, out].
#include <cstdint>
#include <vector>

namespace dustdome::preview {

class Playback {
public:
    Playback(std::int64_t firstFrame, std::int64_t lastFrame, double fps);

    // A new range (a reloaded show): the frame and the loop range are clamped into it.
    void setRange(std::int64_t firstFrame, std::int64_t lastFrame, double fps);

    std::int64_t frame() const { return m_frame; }
    bool playing() const { return m_playing; }
    std::int64_t loopIn() const { return m_in; }
    std::int64_t loopOut() const { return m_out; }
    std::int64_t firstFrame() const { return m_first; }
    std::int64_t lastFrame() const { return m_last; }
    double fps() const { return m_fps; }

    void setPlaying(bool playing);
    void togglePlaying() { setPlaying(!m_playing); }
    // Moves to a frame, clamped to the show's range (scrubbing pauses nothing).
    void scrub(std::int64_t frame);
    // One frame forward (+1) or back (-1), wrapping inside the loop range.
    void step(int direction);
    // Wall-clock time since the last call while playing: advances by whole frames at fps and
    // wraps around the loop range. Returns whether the frame changed.
    bool advance(double seconds);
    // The next (+1) or previous (-1) key frame from `keys` (sorted), if there is one.
    void jumpToKey(int direction, const std::vector<std::int64_t>& keys);

    // The loop range; in and out are swapped when given the wrong way round.
    void setLoopIn(std::int64_t frame);
    void setLoopOut(std::int64_t frame);
    void clearLoop();

private:
    std::int64_t clampFrame(std::int64_t f) const;
    std::int64_t m_first, m_last;
    double m_fps;
    std::int64_t m_frame;
    std::int64_t m_in, m_out;
    bool m_playing = false;
    double m_accumulated = 0.0;  // seconds of play not yet turned into frames
};

}  // namespace dustdome::preview
