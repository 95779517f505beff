// Frame naming, --frames parsing and the --resume check (frames.h), and the contact sheet. No GL.
#include "dustdome/sequence/frames.h"
#include "dustdome/sequence/sequence.h"

#include "dustdome/base/hash.h"
#include "dustdome/image/exr.h"
#include "dustdome/image/png.h"
#include "dustdome/testing/error_of.h"
#include "dustdome/timeline/show.h"

#include <gtest/gtest.h>

#include <cinttypes>
#include <cstdio>
#include <filesystem>
#include <fstream>

namespace dustdome::sequence {
namespace {
namespace fs = std::filesystem;
using testing::errorOf;

const char* k_show = R"(version: 1
show: {name: tiny, fps: 10, frame_start: 3, frame_end: 12}
dome: {size: 32}
nebula:
  dust:
    box: {origin: [-1, -1, -1], size: [2, 2, 2]}
    generator: {resolution: 8}
stars: [{name: s, position: [0, 0, 0]}]
quality: {preset: draft}
output: {directory: frames, pattern: "{show}_{frame:03d}.{ext}"}
)";

timeline::Show tinyShow(const char* text = k_show) {
    return timeline::Show::parse(text, "tiny.yaml", "/tmp/show-dir");
}

TEST(FrameRanges, ParsesSinglesRangesAndLists) {
    EXPECT_EQ(parseFrameRanges("7"), (std::vector<FrameRange>{{7, 7}}));
    EXPECT_EQ(parseFrameRanges("0-9,20-29"), (std::vector<FrameRange>{{0, 9}, {20, 29}}));
    EXPECT_EQ(parseFrameRanges(" 1 - 2 , 5"), (std::vector<FrameRange>{{1, 2}, {5, 5}}));
    EXPECT_EQ(parseFrameRanges("-5--1"), (std::vector<FrameRange>{{-5, -1}}));
}

TEST(FrameRanges, BadItemsAreNamed) {
    EXPECT_NE(errorOf([] { parseFrameRanges("5-3"); }).find("bad item '5-3': the range ends before it starts"),
              std::string::npos);
    EXPECT_NE(errorOf([] { parseFrameRanges("a-b"); }).find("bad item 'a-b'"), std::string::npos);
    EXPECT_NE(errorOf([] { parseFrameRanges("1-2-3"); }).find("bad item '1-2-3'"), std::string::npos);
    EXPECT_NE(errorOf([] { parseFrameRanges("1,,2"); }).find("bad item ''"), std::string::npos);
    EXPECT_NE(errorOf([] { parseFrameRanges(""); }).find("--frames is empty"), std::string::npos);
}

TEST(FrameRanges, SelectionIsSortedUniqueAndInsideTheShow) {
    EXPECT_EQ(selectFrames({}, 3, 6), (std::vector<std::int64_t>{3, 4, 5, 6}));
    EXPECT_EQ(selectFrames({{5, 6}, {3, 5}}, 3, 12), (std::vector<std::int64_t>{3, 4, 5, 6}));
    EXPECT_EQ(errorOf([] { selectFrames({{2, 4}}, 3, 12); }),
              "--frames 2-4 reaches outside the show's frames 3-12");
}

TEST(Layout, FramesFollowTheShowPatternOrTheOptions) {
    const timeline::Show show = tinyShow();
    SequenceLayout l = sequenceLayout(show, {});
    EXPECT_EQ(l.frameFile(7, scene::ImageFormat::Exr), fs::path("/tmp/show-dir/frames/tiny_007.exr"));
    EXPECT_EQ(l.formats, std::vector<scene::ImageFormat>{scene::ImageFormat::Exr});
    OutputSettings s;
    s.directory = "/elsewhere";
    s.pattern = "{show}/f{frame:05d}.{ext}";
    s.png = true;
    l = sequenceLayout(show, s);
    EXPECT_EQ(l.frameFiles(12), (std::vector<fs::path>{"/elsewhere/tiny/f00012.exr",
                                                        "/elsewhere/tiny/f00012.png"}));
    EXPECT_EQ(l.contactSheetFile(), fs::path("/elsewhere/tiny.contact.png"));
    s.pattern = "{show}.exr";
    EXPECT_EQ(errorOf([&] { sequenceLayout(show, s); }),
              "--pattern '{show}.exr' needs a {frame} placeholder so that frames get distinct names");
}

class Inspect : public ::testing::Test {
protected:
    void SetUp() override {
        dir = fs::temp_directory_path() / ("dustdome-frames-test-" + std::to_string(::getpid()));
        fs::remove_all(dir);
        fs::create_directories(dir);
        expected.size = 16;
        expected.showHash = 0x0123456789abcdefull;
        expected.quality = scene::QualityPreset::Draft;
        expected.frame = 4;
    }
    void TearDown() override { fs::remove_all(dir); }

    // A frame as FrameRenderer stamps it.
    fs::path writeFrame(const std::string& name, int size, const std::string& showHash,
                        const std::string& quality, int frame,
                        image::ExrPixelType type = image::ExrPixelType::Half,
                        std::vector<std::string> channels = {"R", "G", "B", "A"}) {
        image::Image img(size, size, std::move(channels));
        for (float& v : img.pixels) v = 0.25f;
        image::ExrWriteOptions o;
        o.pixelType = type;
        o.compression = image::ExrCompression::None;  // big enough to truncate meaningfully
        o.attributes.strings[k_stampShowHash] = showHash;
        o.attributes.strings[k_stampQuality] = quality;
        o.attributes.ints[k_stampFrame] = frame;
        const fs::path p = dir / name;
        image::writeExr(p, img, o);
        return p;
    }

    fs::path dir;
    ExpectedFrame expected;
    const std::string hash = "0123456789abcdef";
};

TEST_F(Inspect, AGoodFrameIsComplete) {
    const fs::path p = writeFrame("ok.exr", 16, hash, "draft", 4);
    const FrameInspection r = inspectFrame(p, expected);
    EXPECT_EQ(r.state, FrameState::Complete) << r.reason;
    EXPECT_EQ(r.reason, "");
}

TEST_F(Inspect, NoFileIsMissing) {
    EXPECT_EQ(inspectFrame(dir / "none.exr", expected).state, FrameState::Missing);
}

TEST_F(Inspect, EachMismatchIsInvalidWithItsReason) {
    auto reason = [&](const fs::path& p) {
        const FrameInspection r = inspectFrame(p, expected);
        EXPECT_EQ(r.state, FrameState::Invalid) << p;
        return r.reason;
    };
    EXPECT_NE(reason(writeFrame("size.exr", 8, hash, "draft", 4)).find("is 8x8, not 16x16"), std::string::npos);
    EXPECT_NE(reason(writeFrame("hash.exr", 16, "ffffffffffffffff", "draft", 4))
                  .find("rendered from another version of the show"), std::string::npos);
    EXPECT_NE(reason(writeFrame("q.exr", 16, hash, "final", 4)).find("rendered at quality final, not draft"),
              std::string::npos);
    EXPECT_NE(reason(writeFrame("f.exr", 16, hash, "draft", 5)).find("stamped as frame 5, not 4"),
              std::string::npos);
    EXPECT_NE(reason(writeFrame("t.exr", 16, hash, "draft", 4, image::ExrPixelType::Float))
                  .find("channel R is not half"), std::string::npos);
    EXPECT_NE(reason(writeFrame("c.exr", 16, hash, "draft", 4, image::ExrPixelType::Half, {"R", "G", "B"}))
                  .find("has no channel A"), std::string::npos);
    std::ofstream(dir / "junk.exr") << "not an exr";
    EXPECT_NE(reason(dir / "junk.exr").find("cannot be read as EXR"), std::string::npos);
}

TEST_F(Inspect, ATruncatedFrameIsInvalid) {
    const fs::path p = writeFrame("cut.exr", 16, hash, "draft", 4);
    const auto full = fs::file_size(p);
    fs::resize_file(p, full - full / 3);
    const FrameInspection r = inspectFrame(p, expected);
    EXPECT_EQ(r.state, FrameState::Invalid);
    EXPECT_NE(r.reason, "");
}

TEST_F(Inspect, PngPreviewsAreCheckedByTheirTextStamps) {
    image::Image img(16, 16, {"R", "G", "B", "A"});
    image::PngWriteOptions o;
    o.text[k_stampShowHash] = hash;
    o.text[k_stampQuality] = "draft";
    o.text[k_stampFrame] = "4";
    image::writePng(dir / "ok.png", img, o);
    EXPECT_EQ(inspectFrame(dir / "ok.png", expected).state, FrameState::Complete);
    o.text[k_stampQuality] = "preview";
    image::writePng(dir / "bad.png", img, o);
    EXPECT_EQ(inspectFrame(dir / "bad.png", expected).state, FrameState::Invalid);
}

TEST_F(Inspect, AFrameIsCompleteOnlyWhenAllItsFilesAre) {
    const timeline::Show show = tinyShow();
    OutputSettings s;
    s.directory = dir;
    s.png = true;
    const SequenceLayout l = sequenceLayout(show, s);
    ExpectedFrame e = expectedFrame(show, s, 4);
    EXPECT_EQ(e.size, 32);
    EXPECT_EQ(e.quality, scene::QualityPreset::Draft);
    char h[17];
    std::snprintf(h, sizeof h, "%016" PRIx64, show.info().sourceHash);
    writeFrame("tiny_004.exr", 32, h, "draft", 4);
    EXPECT_EQ(inspectFrameFiles(l, e).state, FrameState::Missing);  // no PNG yet
    image::PngWriteOptions o;
    o.text = {{k_stampShowHash, h}, {k_stampQuality, "draft"}, {k_stampFrame, "4"}};
    image::writePng(dir / "tiny_004.png", image::Image(32, 32, {"R", "G", "B", "A"}), o);
    EXPECT_EQ(inspectFrameFiles(l, e).state, FrameState::Complete);
    s.quality = scene::QualityPreset::Final;  // --quality final: the draft frame must be redone
    EXPECT_EQ(inspectFrameFiles(l, expectedFrame(show, s, 4)).state, FrameState::Invalid);
}

TEST(ContactSheet, ThumbnailsAreTiledInFrameOrderOnBlack) {
    std::vector<image::Image> previews;
    for (int i = 0; i < 5; ++i) {
        image::Image p(8, 8, {"R", "G", "B", "A"});
        for (int y = 0; y < 8; ++y)
            for (int x = 0; x < 8; ++x) {
                p.at(x, y, 0) = float(i) / 4.0f;
                p.at(x, y, 3) = x < 4 ? 1.0f : 0.5f;  // straight alpha: composited on black
            }
        previews.push_back(p);
    }
    const image::Image s = contactSheet(previews, 4);
    // ceil(sqrt(5)) = 3 columns, 2 rows, 4-pixel thumbnails with 2-pixel gaps.
    EXPECT_EQ(s.width, 3 * 6 + 2);
    EXPECT_EQ(s.height, 2 * 6 + 2);
    EXPECT_FLOAT_EQ(s.at(2, 2, 0), 0.0f);                 // frame 0
    EXPECT_FLOAT_EQ(s.at(2 + 6, 2, 0), 0.25f);            // frame 1, opaque half
    EXPECT_FLOAT_EQ(s.at(2 + 6 + 3, 2, 0), 0.125f);       // frame 1, alpha 0.5
    EXPECT_FLOAT_EQ(s.at(2 + 6, 2 + 6, 0), 1.0f);         // frame 4: second row, second column
    EXPECT_FLOAT_EQ(s.at(2 + 12, 2 + 6, 0), 0.0f);        // no sixth frame
    EXPECT_FLOAT_EQ(s.at(0, 0, 0), 0.0f);                 // gap
}

TEST(Timings, MediansArePerPhase) {
    std::vector<FrameTimings> t(3);
    t[0].rayCasting = 3;
    t[1].rayCasting = 1;
    t[2].rayCasting = 2;
    t[0].writing = 0.5;
    const FrameTimings m = medianTimings(t);
    EXPECT_DOUBLE_EQ(m.rayCasting, 2.0);
    EXPECT_DOUBLE_EQ(m.writing, 0.0);
}

}  // namespace
}  // namespace dustdome::sequence
