// Frame sets: compressed printing, intersection and chunking into array tasks.
#include "dustdome/farm/frame_set.h"

#include <gtest/gtest.h>

namespace dustdome::farm {
namespace {

TEST(FrameSet, CompressesAFrameListIntoRanges) {
    const FrameSet s = FrameSet::of({59, 3, 4, 5, 0, 1, 2, 43, 44, 4, 10});
    EXPECT_EQ(s.str(), "0-5,10,43-44,59");
    EXPECT_EQ(s.count(), 10);
    EXPECT_EQ(s.frames(), (std::vector<std::int64_t>{0, 1, 2, 3, 4, 5, 10, 43, 44, 59}));
    EXPECT_EQ(FrameSet().str(), "");
    EXPECT_EQ(FrameSet::of({-5, -4, -3, -1}).str(), "-5--3,-1");  // as render --frames reads it
    EXPECT_TRUE(FrameSet::of({}).empty());
}

// The set of the frames of inclusive runs.
FrameSet runsOf(std::initializer_list<FrameRun> runs) {
    std::vector<std::int64_t> frames;
    for (const FrameRun& r : runs)
        for (std::int64_t f = r.first; f <= r.last; ++f) frames.push_back(f);
    return FrameSet::of(frames);
}

TEST(FrameSet, IntersectsRuns) {
    const FrameSet a = runsOf({{0, 10}, {20, 30}, {40, 40}});
    const FrameSet b = runsOf({{5, 25}, {40, 50}});
    EXPECT_EQ(a.str(), "0-10,20-30,40");
    EXPECT_EQ(a.intersect(b).str(), "5-10,20-25,40");
    EXPECT_EQ(b.intersect(a).str(), "5-10,20-25,40");
    EXPECT_TRUE(a.intersect(FrameSet::range(11, 19)).empty());
    EXPECT_TRUE(a.contains(40));
    EXPECT_FALSE(a.contains(39));
    EXPECT_FALSE(a.contains(-1));
}

TEST(FrameSet, ChunksARangeIntoTasksOfNFramesWithAShorterLastOne) {
    const auto chunks = FrameSet::range(0, 59).chunks(25);
    ASSERT_EQ(chunks.size(), 3u);
    EXPECT_EQ(chunks[0].str(), "0-24");
    EXPECT_EQ(chunks[1].str(), "25-49");
    EXPECT_EQ(chunks[2].str(), "50-59");
    EXPECT_EQ(FrameSet::range(10, 19).chunks(10).size(), 1u);
    EXPECT_EQ(FrameSet::range(10, 19).chunks(100).front().str(), "10-19");
    // One frame per task.
    const auto single = FrameSet::range(3, 5).chunks(1);
    ASSERT_EQ(single.size(), 3u);
    EXPECT_EQ(single[2].str(), "5");
}

TEST(FrameSet, ChunksOfAFrameListSpanGapsAndCoverEveryFrameOnce) {
    const FrameSet missing = FrameSet::of({2, 5, 6, 7, 8, 9, 20, 30, 31});  // 9 frames
    const auto chunks = missing.chunks(4);
    ASSERT_EQ(chunks.size(), 3u);
    EXPECT_EQ(chunks[0].str(), "2,5-7");
    EXPECT_EQ(chunks[1].str(), "8-9,20,30");
    EXPECT_EQ(chunks[2].str(), "31");
    std::vector<std::int64_t> all;
    for (const FrameSet& c : chunks) {
        EXPECT_LE(c.count(), 4);
        for (std::int64_t f : c.frames()) all.push_back(f);
    }
    EXPECT_EQ(all, missing.frames());
}

}  // namespace
}  // namespace dustdome::farm
