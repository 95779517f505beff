#pragma once
// Sets of frame numbers as a farm sees them: parsed from and printed as compressed ranges
// ("0-41,43-59"), and cut into the chunks that become the tasks of a job array.
#include <cstdint>
#include <string>
#include <vector>

namespace dustdome::farm {

// An inclusive run of frames, first <= last.
struct FrameRun {
    std::int64_t first = 0;
    std::int64_t last = 0;

    std::int64_t count() const { return last - first + 1; }
    bool operator==(const FrameRun&) const = default;
};

// A sorted set of frame numbers, stored as maximal runs. (`--frames` text is parsed by
// sequence::parseFrameRanges, as `dustdome render` parses it.)
class FrameSet {
public:
    FrameSet() = default;
    static FrameSet range(std::int64_t first, std::int64_t last);  // first <= last
    static FrameSet of(std::vector<std::int64_t> frames);          // any order, duplicates ok

    const std::vector<FrameRun>& runs() const { return m_runs; }
    std::int64_t count() const;
    bool empty() const { return m_runs.empty(); }
    bool contains(std::int64_t frame) const;
    std::vector<std::int64_t> frames() const;
    FrameSet intersect(const FrameSet& other) const;

    // "0-41,43-59", as `dustdome render --frames` reads it; a single frame prints as "43"; the
    // empty set as "".
    std::string str() const;

    // Consecutive pieces of at most `framesPerChunk` frames each, in order; a piece may span
    // several runs (with --missing-only the frames need not be contiguous). framesPerChunk >= 1.
    std::vector<FrameSet> chunks(std::int64_t framesPerChunk) const;

    bool operator==(const FrameSet&) const = default;

private:
    void add(std::int64_t frame);  // frames must arrive in increasing order
    std::vector<FrameRun> m_runs;
};

}  // namespace dustdome::farm
