// Frame naming, --frames parsing and the --resume check (frames.h), and the contact sheet. No GL.
#include "dustdome/sequence/frames.h"
#include "dustdome/sequence/movie.h"
#include "dustdome/sequence/sequence.h"

#include "dustdome/base/hash.h"
#include "dustdome/image/exr.h"
#include "dustdome/image/jpeg.h"
#include "dustdome/image/png.h"
#include "dustdome/image/tiff.h"
#include "dustdome/testing/error_of.h"
#include "dustdome/testing/scratch.h"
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

TEST(Movie, TimecodeIsSmpteNonDropFrameAtTheNominalRate) {
    // SMPTE ST 12-1 HH:MM:SS:FF, counted at round(fps) frames per second.
    EXPECT_EQ(timecode(0, 30), "00:00:00:00");
    EXPECT_EQ(timecode(412, 30), "00:00:13:22");  // 412 = 13 * 30 + 22
    EXPECT_EQ(timecode(30 * 3600 + 1, 30), "01:00:00:01");
    EXPECT_EQ(timecode(25, 25), "00:00:01:00");
    EXPECT_EQ(timecode(2997, 29.97), "00:01:39:27");  // counted at 30: 2997 = 99 * 30 + 27
    EXPECT_EQ(burnInLines(7, 10, true, true), (std::vector<std::string>{"7", "00:00:00:07"}));
    EXPECT_EQ(burnInLines(7, 10, false, true), (std::vector<std::string>{"00:00:00:07"}));
    EXPECT_EQ(parseMovieCodec("prores"), MovieCodec::ProRes);
    EXPECT_EQ(errorOf([] { parseMovieCodec("vp9"); }),
              "--codec must be h264, hevc or prores (got 'vp9')");
    EXPECT_EQ(frameNumberInName("show_00412.png"), 412);
}

TEST(FrameRanges, ParsesSinglesRangesAndLists) {
    EXPECT_EQ(parseFrameRanges("7"), (std::vector<FrameRange>{{7, 7}}));
    EXPECT_EQ(parseFrameRanges("0-9,20-29"), (std::vector<FrameRange>{{0, 9}, {20, 29}}));
    EXPECT_EQ(parseFrameRanges(" 1 - 2 , 5"), (std::vector<FrameRange>{{1, 2}, {5, 5}}));
    EXPECT_EQ(parseFrameRanges("-5--1"), (std::vector<FrameRange>{{-5, -1}}));
    // Every S-th frame (issue 20: `--frames 0-599:60` was refused).
    EXPECT_EQ(parseFrameRanges("0-599:60"), (std::vector<FrameRange>{{0, 599, 60}}));
    EXPECT_EQ(parseFrameRanges("-10--1 : 3, 4"), (std::vector<FrameRange>{{-10, -1, 3}, {4, 4}}));
}

TEST(FrameRanges, BadItemsAreNamed) {
    EXPECT_NE(errorOf([] { parseFrameRanges("5-3"); }).find("bad item '5-3': the range ends before it starts"),
              std::string::npos);
    EXPECT_NE(errorOf([] { parseFrameRanges("a-b"); }).find("bad item 'a-b'"), std::string::npos);
    EXPECT_NE(errorOf([] { parseFrameRanges("1-2-3"); }).find("bad item '1-2-3'"), std::string::npos);
    EXPECT_NE(errorOf([] { parseFrameRanges("1,,2"); }).find("bad item ''"), std::string::npos);
    EXPECT_NE(errorOf([] { parseFrameRanges(""); }).find("--frames is empty"), std::string::npos);
    for (const char* bad : {"0-9:0", "0-9:-2", "0-9:x", "0-9:", "5:2"})
        EXPECT_NE(errorOf([&] { parseFrameRanges(bad); }).find(std::string("bad item '") + bad + "'"),
                  std::string::npos) << bad;
}

TEST(FrameRanges, SelectionIsSortedUniqueAndInsideTheShow) {
    EXPECT_EQ(selectFrames({}, 3, 6), (std::vector<std::int64_t>{3, 4, 5, 6}));
    EXPECT_EQ(selectFrames({{5, 6}, {3, 5}}, 3, 12), (std::vector<std::int64_t>{3, 4, 5, 6}));
    EXPECT_EQ(errorOf([] { selectFrames({{2, 4}}, 3, 12); }),
              "--frames 2-4 reaches outside the show's frames 3-12");
    // Steps: from the range's first frame, merged with the other items, each frame once.
    EXPECT_EQ(selectFrames({{0, 599, 60}}, 0, 599),
              (std::vector<std::int64_t>{0, 60, 120, 180, 240, 300, 360, 420, 480, 540}));
    EXPECT_EQ(selectFrames({{3, 12, 4}, {5, 7}}, 3, 12), (std::vector<std::int64_t>{3, 5, 6, 7, 11}));
    // Counted before listing: a step does not get round the limit of one render.
    EXPECT_EQ(errorOf([] { selectFrames({{0, 2'000'000'000, 1000}, {0, 999'999, 1}}, 0, 2'000'000'000); }),
              "--frames 0-999999,0-2000000000:1000 selects 3000001 frames, more than one render takes "
              "(1000000); render it in parts with --frames, or with dustdome farm");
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

TEST(Layout, DeliveryFormatsComeFromTheShowOrFormat) {
    // Issue 20 item 6: EXR (half/float), PNG and TIFF (8/16 bits), JPEG, chosen in the show or
    // with --format; the EXR master is always written.
    EXPECT_EQ(parseDeliveryFormats("exr-float,png16,tiff16,jpeg"),
              (std::vector<DeliveryFormat>{{scene::ImageFormat::Exr, 32},
                                           {scene::ImageFormat::Png, 16},
                                           {scene::ImageFormat::Tiff, 16},
                                           {scene::ImageFormat::Jpeg, 8}}));
    EXPECT_EQ(parseDeliveryFormats(" png , tiff"),
              (std::vector<DeliveryFormat>{{scene::ImageFormat::Png, 8}, {scene::ImageFormat::Tiff, 8}}));
    EXPECT_EQ(errorOf([] { parseDeliveryFormats("png,jpg"); }),
              "--format 'png,jpg': unknown format 'jpg' (known: exr, exr-float, png, png16, tiff, "
              "tiff16, jpeg)");
    EXPECT_EQ(errorOf([] { parseDeliveryFormats("png,png16"); }),
              "--format 'png,png16': png is named twice (one depth per format)");
    EXPECT_EQ(errorOf([] { parseDeliveryFormats(""); }),
              "--format '': unknown format '' (known: exr, exr-float, png, png16, tiff, tiff16, jpeg)");

    const timeline::Show show = tinyShow();
    OutputSettings s;
    s.formats = parseDeliveryFormats("png16,tiff,jpeg");
    SequenceLayout l = sequenceLayout(show, s);
    EXPECT_EQ(l.frameFiles(7),
              (std::vector<fs::path>{"/tmp/show-dir/frames/tiny_007.exr", "/tmp/show-dir/frames/tiny_007.png",
                                     "/tmp/show-dir/frames/tiny_007.tif", "/tmp/show-dir/frames/tiny_007.jpg"}));
    EXPECT_EQ(l.output.pngBits, 16);
    EXPECT_EQ(l.output.tiffBits, 8);
    EXPECT_EQ(l.output.exrPixelType, scene::ExrPixelType::Half);
    ExpectedFrame e = expectedFrame(show, s, 4);
    EXPECT_EQ(e.pngBits, 16);
    EXPECT_EQ(e.tiffBits, 8);
    s.formats = parseDeliveryFormats("exr-float");
    l = sequenceLayout(show, s);
    EXPECT_EQ(l.formats, std::vector<scene::ImageFormat>{scene::ImageFormat::Exr});
    EXPECT_EQ(l.output.exrPixelType, scene::ExrPixelType::Float);
    EXPECT_EQ(expectedFrame(show, s, 4).exrPixelType, scene::ExrPixelType::Float);

    // The show's own keys, and --format in their place.
    std::string text = k_show;
    text.replace(text.find("output: {"), std::string("output: {").size(),
                 "output: {formats: [jpeg, tiff], tiff_bits: 8, jpeg_quality: 80, ");
    const timeline::Show withFormats = tinyShow(text.c_str());
    l = sequenceLayout(withFormats, {});
    EXPECT_EQ(l.formats, (std::vector<scene::ImageFormat>{scene::ImageFormat::Exr, scene::ImageFormat::Jpeg,
                                                          scene::ImageFormat::Tiff}));
    EXPECT_EQ(l.output.tiffBits, 8);
    EXPECT_EQ(l.output.jpegQuality, 80);
    s.formats = parseDeliveryFormats("png");
    EXPECT_EQ(sequenceLayout(withFormats, s).formats,
              (std::vector<scene::ImageFormat>{scene::ImageFormat::Exr, scene::ImageFormat::Png}));
}

TEST(Layout, ImersaNamingIsNameUnderscoreFiveDigits) {
    EXPECT_EQ(namingPattern("imersa"), "{show}_{frame:05d}.{ext}");
    EXPECT_EQ(errorOf([] { namingPattern("imax"); }), "unknown naming 'imax' (known: imersa)");
    OutputSettings s;
    s.pattern = namingPattern("imersa");
    s.formats = parseDeliveryFormats("png");
    const SequenceLayout l = sequenceLayout(tinyShow(), s);
    EXPECT_EQ(l.frameFile(7, scene::ImageFormat::Png), fs::path("/tmp/show-dir/frames/tiny_00007.png"));
    EXPECT_EQ(frameOfFile(l, "tiny_00007.png"), 7);
    EXPECT_EQ(frameOfFile(l, "tiny_00012.exr"), 12);
}

TEST(Stamps, TiffAndJpegStampsAreOneJsonObject) {
    const std::map<std::string, std::string> stamps{
        {k_stampFrame, "4"}, {k_stampParameters, "{\"a\": [1, 2],\n \"b\": \"\\u00e9\"}"}};
    EXPECT_EQ(stampsFromText(stampsAsText(stamps)), stamps);
    EXPECT_TRUE(stampsFromText("not json").empty());
    EXPECT_TRUE(stampsFromText("[1, 2]").empty());
    EXPECT_EQ(stampsFromText(R"({"k": "v", "n": 3})"), (std::map<std::string, std::string>{{"k", "v"}}));
}

class Inspect : public ::testing::Test {
protected:
    void SetUp() override {
        dir = fs::temp_directory_path() / ("dustdome-frames-test-" + std::to_string(::getpid()));
        fs::remove_all(dir);
        fs::create_directories(dir);
        expected.size = 16;
        expected.parameters = params;
        expected.quality = scene::QualityPreset::Draft;
        expected.frame = 4;
    }
    void TearDown() override { fs::remove_all(dir); }

    // A frame as FrameRenderer stamps it.
    fs::path writeFrame(const std::string& name, int size, const std::string& stateHash,
                        const std::string& quality, int frame,
                        image::ExrPixelType type = image::ExrPixelType::Half,
                        std::vector<std::string> channels = {"R", "G", "B", "A"}) {
        image::Image img(size, size, std::move(channels));
        for (float& v : img.pixels) v = 0.25f;
        image::ExrWriteOptions o;
        o.pixelType = type;
        o.compression = image::ExrCompression::None;  // big enough to truncate meaningfully
        o.attributes.strings[k_stampStateHash] = stateHash;
        o.attributes.strings[k_stampParameters] = stampedParams;
        o.attributes.strings[k_stampQuality] = quality;
        o.attributes.ints[k_stampFrame] = frame;
        const fs::path p = dir / name;
        image::writeExr(p, img, o);
        return p;
    }

    static std::string hex(std::uint64_t v) {
        char h[17];
        std::snprintf(h, sizeof h, "%016" PRIx64, v);
        return h;
    }

    fs::path dir;
    ExpectedFrame expected;
    // A scene state as scene::toJson writes it (abridged).
    const std::string params =
        R"({"show":{"name":"tiny","source_file":"a.yaml","source_hash":"01","frame_end":7},)"
        R"("camera":{"position":[0,0,3],"exposure":0},"stars":[{"name":"s","luminosity":1}]})";
    std::string stampedParams = params;
    const std::string hash = hex(frameStateHash(params));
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
    // Another state: the keys that changed are named.
    stampedParams = R"({"show":{"name":"tiny"},"camera":{"position":[0,0,3],"exposure":1},)"
                    R"("stars":[{"name":"s","luminosity":2}]})";
    EXPECT_TRUE(reason(writeFrame("hash.exr", 16, hex(frameStateHash(stampedParams)), "draft", 4))
                    .ends_with(" was rendered before camera.exposure, stars[0].luminosity changed"));
    stampedParams = params;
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
    o.text[k_stampStateHash] = hash;
    o.text[k_stampQuality] = "draft";
    o.text[k_stampFrame] = "4";
    image::writePng(dir / "ok.png", img, o);
    EXPECT_EQ(inspectFrame(dir / "ok.png", expected).state, FrameState::Complete);
    o.text[k_stampQuality] = "preview";
    image::writePng(dir / "bad.png", img, o);
    EXPECT_EQ(inspectFrame(dir / "bad.png", expected).state, FrameState::Invalid);
}

TEST_F(Inspect, TiffAndJpegPreviewsAreCheckedByTheirStampsAndDepth) {
    image::Image img(16, 16, {"R", "G", "B", "A"});
    for (float& v : img.pixels) v = 0.5f;
    std::map<std::string, std::string> stamps{
        {k_stampStateHash, hash}, {k_stampQuality, "draft"}, {k_stampFrame, "4"}};
    expected.tiffBits = 16;
    image::writeTiff(dir / "ok.tif", img, {.bitDepth = 16, .description = stampsAsText(stamps)});
    EXPECT_EQ(inspectFrame(dir / "ok.tif", expected).state, FrameState::Complete)
        << inspectFrame(dir / "ok.tif", expected).reason;
    image::writeTiff(dir / "eight.tif", img, {.bitDepth = 8, .description = stampsAsText(stamps)});
    EXPECT_TRUE(inspectFrame(dir / "eight.tif", expected).reason.ends_with("has 8-bit samples, not 16-bit"))
        << inspectFrame(dir / "eight.tif", expected).reason;
    image::writeJpeg(dir / "ok.jpg", img, {.comment = stampsAsText(stamps)});
    EXPECT_EQ(inspectFrame(dir / "ok.jpg", expected).state, FrameState::Complete)
        << inspectFrame(dir / "ok.jpg", expected).reason;
    stamps[k_stampFrame] = "5";
    image::writeJpeg(dir / "other.jpg", img, {.comment = stampsAsText(stamps)});
    EXPECT_TRUE(inspectFrame(dir / "other.jpg", expected).reason.ends_with("stamped as frame 5, not 4"));
    image::writeJpeg(dir / "none.jpg", img);
    EXPECT_EQ(inspectFrame(dir / "none.jpg", expected).state, FrameState::Invalid);
    std::ofstream(dir / "junk.jpg") << "not a jpeg";
    EXPECT_NE(inspectFrame(dir / "junk.jpg", expected).reason.find("cannot be read as JPEG"), std::string::npos);
    // A PNG of the wrong depth (a --format png16 render finds 8-bit previews) is redone.
    image::PngWriteOptions o;
    o.text = stamps;
    o.text[k_stampFrame] = "4";
    image::writePng(dir / "eight.png", img, o);
    expected.pngBits = 16;
    EXPECT_TRUE(inspectFrame(dir / "eight.png", expected).reason.ends_with("has 8-bit samples, not 16-bit"));
}

TEST(FrameState, TheHashIsOfWhatReachesThePixels) {
    // Issue 20 item 3: editing a show re-renders only the frames whose evaluated state changed.
    // The show file's identity, frame range and the output folder do not reach the pixels.
    const std::string a =
        R"({"show":{"name":"n","source_file":"a.yaml","source_hash":"01","frame_start":0,"frame_end":9},)"
        R"("camera":{"exposure":0},"output":{"directory":"x","exr_colorspace":"ACES2065-1"}})";
    const std::string b =
        R"({"show":{"name":"n","source_file":"b.yaml","source_hash":"02","frame_start":0,"frame_end":99},)"
        R"("camera":{"exposure":0},"output":{"directory":"y","exr_colorspace":"ACES2065-1"}})";
    EXPECT_EQ(frameStateHash(a), frameStateHash(b));
    EXPECT_TRUE(changedStateKeys(a, b).empty());
    const std::string c =
        R"({"show":{"name":"n"},"camera":{"exposure":0.5},"output":{"exr_colorspace":"ACEScg"}})";
    EXPECT_NE(frameStateHash(a), frameStateHash(c));
    EXPECT_EQ(changedStateKeys(a, c), (std::vector<std::string>{"camera.exposure", "output.exr_colorspace"}));
    // Keys only on one side count; the list is cut after `limit`.
    EXPECT_EQ(changedStateKeys(R"({"stars":[{"p":1}]})", R"({"stars":[{"p":1},{"p":2}]})"),
              std::vector<std::string>{"stars[1].p"});
    EXPECT_EQ(changedStateKeys(R"({"a":1,"b":1,"c":1})", R"({"a":2,"b":2,"c":2})", 2),
              (std::vector<std::string>{"a", "b", "..."}));
    // A damaged stamp is a state of its own, with no keys to name.
    EXPECT_NE(frameStateHash("{not json"), frameStateHash(a));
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
    const std::string h = hex(frameStateHash(e.parameters));
    stampedParams = e.parameters;
    writeFrame("tiny_004.exr", 32, h, "draft", 4);
    EXPECT_EQ(inspectFrameFiles(l, e).state, FrameState::Missing);  // no PNG yet
    image::PngWriteOptions o;
    o.text = {{k_stampStateHash, h}, {k_stampParameters, e.parameters}, {k_stampQuality, "draft"},
              {k_stampFrame, "4"}};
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

// ---- issue 18 ----

TEST(FrameRanges, HugeSelectionsAreRefusedBeforeAnyFrameIsListed) {
    // `--frames 0-100000000` took 2 GB to list (a std::set); a show ending at 10^15 more.
    EXPECT_EQ(errorOf([] {
                  selectFrames({{0, 100000000}}, 0, 2147483647);
              }),
              "--frames 0-100000000 selects 100000001 frames, more than one render takes "
              "(1000000); render it in parts with --frames, or with dustdome farm");
    EXPECT_EQ(errorOf([] { selectFrames({}, 0, 2147483647); }),
              "the show has 2147483648 frames (0-2147483647), more than one render takes "
              "(1000000); render it in parts with --frames, or with dustdome farm");
    // Overlapping ranges count once.
    EXPECT_EQ(selectFrames({{0, 999999}, {5, 10}}, 0, 2000000).size(), 1000000u);
    EXPECT_EQ(toString(rangesOf({1, 2, 3, 7, 9, 10})), "1-3,7,9-10");
}

TEST(Layout, FramePathsStayInsideTheOutputFolder) {
    const timeline::Show show = tinyShow();
    OutputSettings s;
    s.directory = "/elsewhere";
    s.pattern = "/usr/lib/libz.so.{frame:01d}";
    EXPECT_EQ(errorOf([&] { sequenceLayout(show, s); }),
              "--pattern '/usr/lib/libz.so.{frame:01d}' must be relative to the output folder, "
              "not an absolute path");
    s.pattern = "a/../../{frame}.{ext}";
    EXPECT_EQ(errorOf([&] { sequenceLayout(show, s); }),
              "--pattern 'a/../../{frame}.{ext}' must not leave the output folder (a '..' "
              "component)");
    s.pattern = "./{show}{frame}.{ext}";
    EXPECT_EQ(errorOf([&] { sequenceLayout(show, s); }),
              "--pattern './{show}{frame}.{ext}' gives the path './tiny0.exr', whose component "
              "'.' is not a file or folder name; frames must stay in the output folder");
}

TEST(Layout, AFramesFileNamesItsFrame) {
    const timeline::Show show = tinyShow();
    OutputSettings s;
    s.directory = "/out";
    s.pattern = "{show}1/{frame}1.{ext}";  // digits of the pattern beside the frame's
    const SequenceLayout l = sequenceLayout(show, s);
    EXPECT_EQ(frameOfFile(l, "tiny1/121.exr"), 12);
    EXPECT_EQ(frameOfFile(l, "tiny1/11.png"), 1);
    EXPECT_EQ(frameOfFile(l, "tiny1/-51.exr"), -5);
    EXPECT_EQ(frameOfFile(l, "tiny1/12.exr"), std::nullopt);  // frame 1's file is 11.exr
    // Every delivery format's extension names a frame (what a killed render left of a TIFF is
    // cleaned up too), any other does not.
    EXPECT_EQ(frameOfFile(l, "tiny1/121.tif"), 12);
    EXPECT_EQ(frameOfFile(l, "tiny1/121.jpg"), 12);
    EXPECT_EQ(frameOfFile(l, "tiny1/121.txt"), std::nullopt);
    EXPECT_EQ(frameOfFile(sequenceLayout(show, {}), "tiny_007.exr"), 7);
}

class Claims : public ::testing::Test {
protected:
    Claims() {
        OutputSettings s;
        s.directory = dir;
        layout = sequenceLayout(tinyShow(), s);
    }
    const dustdome::testing::Scratch scratch{
        "sequence", ::testing::UnitTest::GetInstance()->current_test_info()->name()};
    const fs::path& dir = scratch.dir;
    SequenceLayout layout;
};

TEST_F(Claims, OverlappingRendersIntoOneFolderAreRefusedDisjointOnesRun) {
    // Two renders of the same frames ran at once and the last writer won.
    const OutputClaim first(layout, {3, 4, 5, 6}, false);
    ASSERT_TRUE(first.held());
    const std::string e = errorOf([&] { OutputClaim second(layout, {6, 7}, false); });
    const std::string start = "frame 6 in " + dir.string() +
                              " is being rendered by another dustdome (pid " +
                              std::to_string(::getpid()) + " on ";
    EXPECT_EQ(e.substr(0, start.size()), start) << e;
    const std::string end = "; wait for it to finish, or render other --frames";
    EXPECT_EQ(e.substr(e.size() - std::min(e.size(), end.size())), end) << e;
    // A farm's chunks: disjoint frames, side by side.
    const OutputClaim chunk(layout, {7, 8}, true);
    EXPECT_TRUE(chunk.held());
    // One contact sheet at a time.
    EXPECT_NE(errorOf([&] {
                  OutputClaim sheet(layout, {9}, true);
              }).find(layout.contactSheetFile().string() + " is being written by another dustdome"),
              std::string::npos);
}

TEST_F(Claims, AClaimIsReleasedAndAStaleOneRemoved) {
    { const OutputClaim first(layout, {3, 4}, false); }
    EXPECT_TRUE(OutputClaim(layout, {3, 4}, false).held());
    // A claim whose render was killed: its file is there, its lock is not held.
    fs::create_directories(dir / ".dustdome");
    std::ofstream(dir / ".dustdome" / "claim-gone-1-0")
        << "dustdome render claim\npid 1\nframes 3-12\n";
    EXPECT_TRUE(OutputClaim(layout, {3, 4}, false).held());
    EXPECT_FALSE(fs::exists(dir / ".dustdome" / "claim-gone-1-0"));
}

TEST_F(Claims, TemporariesOfClaimedFramesLeftByAKilledRenderAreRemoved) {
    // kill -9 left "NAME.tmp-PID-N" files for ever.
    for (const char* name :
         {"tiny_005.exr.tmp-99999-0", "tiny_012.exr.tmp-4-17", "tiny.contact.png.tmp-5-0",
          "tiny_020.exr.tmp-99999-1", "notes.txt.tmp-99999-0", "tiny_006.exr"})
        std::ofstream(dir / name) << "x";
    const OutputClaim claim(layout, {3, 4, 5, 6, 7, 8, 9, 10, 11, 12}, true);
    EXPECT_EQ(claim.removedTemporaries(), 3u);
    EXPECT_FALSE(fs::exists(dir / "tiny_005.exr.tmp-99999-0"));
    EXPECT_FALSE(fs::exists(dir / "tiny_012.exr.tmp-4-17"));
    EXPECT_FALSE(fs::exists(dir / "tiny.contact.png.tmp-5-0"));
    EXPECT_TRUE(fs::exists(dir / "tiny_020.exr.tmp-99999-1")) << "not a claimed frame";
    EXPECT_TRUE(fs::exists(dir / "notes.txt.tmp-99999-0")) << "not a frame";
    EXPECT_TRUE(fs::exists(dir / "tiny_006.exr")) << "a frame, not a temporary";
}

const char* k_manyStars = R"(show: {name: crowd, duration: 1}
dome: {size: 1024}
nebula: {dust: {generator: {resolution: 128}}}
)";

TEST(Memory, TheWholeRenderIsCheckedNotEachGrid) {
    // 10,000 stars on a 128^3 grid: each depth grid passed the per-grid budget, together they
    // need ~90 GB. Per level 128^3 + 64^3 + 32^3 + 16^3 = 2,396,160 voxels of float32.
    std::string text = k_manyStars;
    text += "stars:\n";
    for (int i = 0; i < 10000; ++i) text += "  - {name: s" + std::to_string(i) + "}\n";
    const timeline::Show show = timeline::Show::parse(text, "crowd.yaml", ".");
    RenderMemoryInputs in;
    in.frames = 30;
    in.gpu = false;
    const RenderMemory m = estimateRenderMemory(show, in);
    EXPECT_EQ(m.dust, 2396160u * 4);
    EXPECT_EQ(m.starDepths, 2396160ull * 4 * 10000);
    EXPECT_EQ(m.litVolume, 128ull * 128 * 128 * 16);  // the CPU's: RGBA float32 at level 0
    // The GPU's: RGBA32F at level 0 per pass of 8 stars (gpu_renderer.cpp), 1250 passes.
    in.gpu = true;
    EXPECT_EQ(estimateRenderMemory(show, in).litVolume, 128ull * 128 * 128 * 16 * 1250);
    in.gpu = false;
    // A 1024^2 dome: full-resolution faces of 2N/pi = 652 pixels (fisheye::fullResolutionFaceSize).
    EXPECT_EQ(m.cubeFaces, 652ull * 652 * 16 * 8);
    {
        // On the GPU the faces stay there (issue 19 item 5): the resampler's cube texture (6
        // faces), the ray-caster's targets and pass sums of one face with their levels (3 x 4/3),
        // and one face's CPU multires combination (4/3 + 2), no CPU copy of the six faces.
        RenderMemoryInputs gpuIn = in;
        gpuIn.gpu = true;
        const std::uint64_t face = 652ull * 652 * 16;
        EXPECT_EQ(estimateRenderMemory(show, gpuIn).cubeFaces, face * 6 + face * 4 + face * 10 / 3);
    }
    EXPECT_EQ(m.domemaster, 1024ull * 1024 * 16 * 5);
    EXPECT_EQ(errorOf([&] { checkRenderMemory(m, std::uint64_t{16} << 30); }),
              "this render needs about 89.7 GiB (dust and its pyramid 9.1 MiB, star depths "
              "89.3 GiB, lit volume 32.0 MiB, cube faces 51.9 MiB, domemaster 80.0 MiB, process 256.0 MiB), more than "
              "the memory budget of 16.0 GiB; use fewer stars, a coarser grid, a smaller --size "
              "or --face-size, or raise the budget (--memory-budget GiB)");
}

TEST(Memory, TheObjectSpaceMultipleScatteringAddsNothingToTheLitVolume) {
    // The lit volume holds the multiply scattered light in its own texels (bake.comp) and the exact
    // zones compute theirs from the moments: 16 bytes per level-0 voxel and pass on the GPU, one
    // pass on the CPU, with or without it (a copy of the multiply scattered part alone for the
    // zones was 16 bytes more per voxel, 512 MiB at 256³ with one pass; issue 19's bar is 256 MiB).
    const std::string base = std::string(k_manyStars) + "stars:\n" + [] {
        std::string list;
        for (int i = 0; i < 9; ++i) list += "  - {name: s" + std::to_string(i) + "}\n";
        return list;
    }();
    const timeline::Show hierarchy = timeline::Show::parse(base, "crowd.yaml", ".");
    const timeline::Show object =
        timeline::Show::parse(base + "quality: {multiple_scattering: object}\n", "crowd.yaml", ".");
    const std::uint64_t grid = 128ull * 128 * 128 * 16;
    for (const bool gpu : {false, true}) {
        RenderMemoryInputs in;
        in.gpu = gpu;
        const std::uint64_t passes = gpu ? 2 : 1;  // 9 stars: two passes of 8 on the GPU
        EXPECT_EQ(estimateRenderMemory(hierarchy, in).litVolume, grid * passes);
        EXPECT_EQ(estimateRenderMemory(object, in).litVolume, grid * passes);
        // The solution itself: the tally grid of the 128³ dust at the show's preset (preview by
        // default: edges at most 32, pyramid level 2, 32³), three RGBA float32 grids each for the
        // 9 stars' solutions, their sum and, on the GPU, its copy.
        EXPECT_EQ(estimateRenderMemory(hierarchy, in).multipleScattering, 0u);
        EXPECT_EQ(estimateRenderMemory(object, in).multipleScattering,
                  32ull * 32 * 32 * 48 * (9 + 1 + (gpu ? 1 : 0)));
        // At final, edges at most 64: pyramid level 1, 64³.
        RenderMemoryInputs finalIn = in;
        finalIn.output.quality = scene::QualityPreset::Final;
        EXPECT_EQ(estimateRenderMemory(object, finalIn).multipleScattering,
                  64ull * 64 * 64 * 48 * (9 + 1 + (gpu ? 1 : 0)));
    }
}

TEST(Memory, TheLitVolumeOfA256CubedSceneWithObjectSpaceMultipleScatteringIs256MiB) {
    // Issue 19's memory bar: the lit volume of a 256³ scene at most 256 MiB of GPU memory, with
    // quality.multiple_scattering: object too. The estimate's formula (docs/limits.md): 16 bytes
    // per level-0 voxel and pass of 8 stars, nothing more for the multiple scattering.
    const std::string show256 = std::string(R"(show: {name: big, duration: 1}
dome: {size: 1024}
nebula: {dust: {generator: {resolution: 256}}}
quality: {multiple_scattering: object}
stars:
)") + [] {
        std::string list;
        for (int i = 0; i < 5; ++i) list += "  - {name: s" + std::to_string(i) + "}\n";
        return list;
    }();
    const timeline::Show show = timeline::Show::parse(show256, "big.yaml", ".");
    RenderMemoryInputs in;
    in.gpu = true;
    const std::uint64_t lit = estimateRenderMemory(show, in).litVolume;
    EXPECT_EQ(lit, 256ull * 256 * 256 * 16);
    EXPECT_LE(lit, std::uint64_t{256} << 20);
}

TEST(Memory, FaceSizeAndContactSheetCount) {
    // --face-size 16384 reached 6.4 GB before failing; a contact sheet kept every full-size
    // preview (16 MB per 1K frame, ~46 GB for fly_through).
    const timeline::Show show = timeline::Show::parse(k_manyStars, "crowd.yaml", ".");
    RenderMemoryInputs in;
    in.faceSize = 16384;
    in.gpu = false;
    EXPECT_EQ(estimateRenderMemory(show, in).cubeFaces, 16384ull * 16384 * 16 * 8);
    in.faceSize = 0;
    in.contactSheet = true;
    in.frames = 2880;  // 54 columns: 4096 / 54 = 75-pixel thumbnails
    EXPECT_EQ(contactThumbnailSize(2880, 1024), 75);
    EXPECT_EQ(contactThumbnailSize(4, 64), 64);  // never above the dome
    EXPECT_EQ(estimateRenderMemory(show, in).contactSheet, 75ull * 75 * 12 * 2880 * 2);
}

TEST(ContactSheet, CaptionsAndTheDomeRimAreDrawnOnEachTile) {
    // Issue 20 item 7: contact sheets had no frame labels. Two black 32² previews, captioned:
    // each cell gains a 10-pixel strip (7 rows of text, 2 above, 1 below) with its label, and a
    // grey circle where the dome circle ends.
    std::vector<image::Image> previews(2, image::Image(32, 32, {"R", "G", "B", "A"}));
    ContactSheetOptions o;
    o.labels = {contactSheetLabel(0, 0.0), contactSheetLabel(412, 13.7333)};
    o.domeRim = true;
    EXPECT_EQ(o.labels[1], "412 13.73s");
    const image::Image s = contactSheet(previews, 32, o);
    ASSERT_EQ(s.width, 2 * 34 + 2);
    ASSERT_EQ(s.height, 32 + 10 + 4);
    // The caption of tile 1 (x from 36): "412" starts with the 4's glyph; its third row (0x0A:
    // columns 1 and 3) in the strip's third row, y = 2 + 32 + 2 + 2.
    const int ox = 36, oy = 2 + 32 + 2;
    EXPECT_FLOAT_EQ(s.at(ox + 1 + 1, oy + 2, 0), 0.85f);
    EXPECT_FLOAT_EQ(s.at(ox + 1 + 3, oy + 2, 0), 0.85f);
    EXPECT_FLOAT_EQ(s.at(ox + 1 + 2, oy + 2, 0), 0.0f);
    // "412 13.73s" is 59 pixels: wider than 32, so only "412" (17 pixels) is drawn.
    double beyond = 0;
    for (int y = oy; y < oy + 7; ++y)
        for (int x = ox + 19; x < ox + 32; ++x) beyond = std::max(beyond, double(s.at(x, y, 0)));
    EXPECT_EQ(beyond, 0.0);
    // The rim: top centre of a tile (its circle's top at y = 0.5 from the tile's edge) is grey,
    // the tile's centre and corner stay black.
    EXPECT_GT(s.at(2 + 16, 2, 0), 0.25f);
    EXPECT_EQ(s.at(2 + 16, 2 + 16, 0), 0.0f);
    EXPECT_EQ(s.at(2, 2, 0), 0.0f);
    // Without options the sheet is the plain grid.
    EXPECT_EQ(contactSheet(previews, 32).height, 32 + 4);
}

TEST(ContactSheet, ASheetOfThumbnailsIsTheSheetOfTheFullPreviews) {
    // renderSequence keeps each frame's thumbnail instead of its preview: the sheet must not
    // change. A thumbnail-sized RGB image is its own thumbnail.
    std::vector<image::Image> full, thumbs;
    for (int i = 0; i < 3; ++i) {
        image::Image p(64, 64, {"R", "G", "B", "A"});
        for (std::size_t k = 0; k < p.pixels.size(); ++k)
            p.pixels[k] = float((k * 7 + std::size_t(i) * 13) % 17) / 16.0f;
        const image::Image one = contactSheet({p}, 16);  // 16 x 16 at (2, 2)
        image::Image t(16, 16, {"R", "G", "B"});
        for (int y = 0; y < 16; ++y)
            for (int x = 0; x < 16; ++x)
                for (std::size_t c = 0; c < 3; ++c) t.at(x, y, c) = one.at(x + 2, y + 2, c);
        full.push_back(std::move(p));
        thumbs.push_back(std::move(t));
    }
    EXPECT_EQ(contactSheet(thumbs, 16).pixels, contactSheet(full, 16).pixels);
}

}  // namespace
}  // namespace dustdome::sequence
