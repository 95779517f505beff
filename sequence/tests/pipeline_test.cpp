// The frame pipeline and `dustdome render`'s sequence logic on a tiny show, with the GL
// ray-caster (llvmpipe here): delivery colour, stamps, --resume, stopping, and that across frames
// of a show only what changed is uploaded or recomputed (issue 7 item 5).
#include "dustdome/sequence/frame_renderer.h"
#include "dustdome/sequence/frames.h"
#include "dustdome/sequence/sequence.h"

#include "dustdome/color/processors.h"
#include "dustdome/image/exr.h"
#include "dustdome/image/png.h"
#include "dustdome/timeline/show.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>

#include <unistd.h>

namespace dustdome::sequence {
namespace {
namespace fs = std::filesystem;

// The camera flies and the star's luminosity, R_V and the density scale are animated: per-frame
// values only.
const char* k_show = R"(version: 1
show: {name: tiny, fps: 10, frame_start: 0, frame_end: 3}
dome: {size: 32, tilt: 20}
camera:
  position:
    keys: [{t: 0, value: [0, 0.2, 3]}, {t: 0.3, value: [1, 0.3, 2.8]}]
  look_at: [0, 0, 0]
  exposure: 1
nebula:
  dust:
    density: 0.8
    density_scale:
      keys: [{t: 0, value: 1}, {t: 0.3, value: 1.5}]
    box: {origin: [-1, -1, -1], size: [2, 2, 2]}
    generator: {resolution: 12}
  optics:
    rv:
      keys: [{t: 0, value: 3.1}, {t: 0.3, value: 4.0}]
stars:
  - name: s
    position: [0, 0, 0]
    luminosity:
      keys: [{t: 0, value: 1}, {t: 0.3, value: 3}]
quality: {preset: draft}
)";

// Small scattering tables (as core/render's preparer tests use): the pipeline, not the tables'
// accuracy, is under test here, and the default ones take a minute to compute.
optics::ScatteringTableParams smallTables() {
    optics::ScatteringTableParams p;
    p.grid = {.tauCount = 11, .tauMin = 0, .tauMax = 10, .muBins = 12};
    p.photons = 500;
    return p;
}

class Pipeline : public ::testing::Test {
protected:
    void SetUp() override {
        dir = fs::temp_directory_path() / ("dustdome-pipeline-test-" + std::to_string(::getpid()));
        fs::remove_all(dir);
        fs::create_directories(dir);
        ::setenv("DUSTDOME_CACHE_DIR", (dir / "cache").c_str(), 1);
        clearStopRequest();
    }
    void TearDown() override {
        clearStopRequest();
        fs::remove_all(dir);
    }
    timeline::Show show() const { return timeline::Show::parse(k_show, "tiny.yaml", dir); }
    RenderOptions options() const {
        RenderOptions o;
        o.output.directory = dir / "out";
        o.output.png = true;
        o.quiet = true;
        o.faceSize = 16;
        o.tableParams = smallTables();
        return o;
    }
    // Files left under temporary names (AtomicFile's "<name>.tmp-<pid>-<n>").
    int temporaries() const {
        int n = 0;
        for (const auto& e : fs::recursive_directory_iterator(dir / "out"))
            n += e.path().filename().string().find(".tmp-") != std::string::npos;
        return n;
    }
    fs::path dir;
};

TEST_F(Pipeline, OnlyRaysAreRecomputedWhenPerFrameParametersChange) {
    const timeline::Show s = show();
    FrameRendererOptions ro;
    ro.faceSize = 16;
    ro.quietFallback = true;
    ro.tableParams = smallTables();
    FrameRenderer r(ro);
    scene::SceneState state;
    s.evaluateFrame(0, state);
    r.renderDome(state);
    const render::PrepareStats prep = r.prepareStats();
    const std::optional<render::GpuRenderStats> gpu = r.gpuStats();
    for (std::int64_t f = 1; f <= 3; ++f) {
        s.evaluateFrame(f, state);
        r.renderDome(state);
    }
    EXPECT_EQ(r.prepareStats().dustBuilds, prep.dustBuilds);
    EXPECT_EQ(r.prepareStats().illuminationBuilds, prep.illuminationBuilds);
    EXPECT_EQ(r.prepareStats().tableBuilds, prep.tableBuilds);
    ASSERT_TRUE(r.usesGpu()) << "this test checks the GPU uploads; it needs a GL context";
    EXPECT_EQ(r.gpuStats()->volumeUploads, gpu->volumeUploads);
    EXPECT_EQ(r.gpuStats()->depthUploads, gpu->depthUploads);
    EXPECT_EQ(r.gpuStats()->tableUploads, gpu->tableUploads);
    EXPECT_GT(r.gpuStats()->dispatches, gpu->dispatches) << "the rays are cast again";
}

TEST_F(Pipeline, TheExrIsTheDomeInTheDeliverySpaceWithExposureAndStamps) {
    const timeline::Show s = show();
    FrameRendererOptions ro;
    ro.faceSize = 16;
    ro.quietFallback = true;
    ro.tableParams = smallTables();
    FrameRenderer r(ro);
    const scene::SceneState state = s.evaluateFrame(2);
    const image::Image dome = r.renderDome(state);
    ASSERT_EQ(dome.width, 32);
    FrameFiles files;
    files.exr = dir / "f.exr";
    files.exrPixelType = image::ExrPixelType::Float;
    r.deliver(state, dome, files);
    image::ExrAttributes a;
    const image::Image back = image::readExr(files.exr, &a);
    // The expected delivery: 2^exposure, then the working space to ACES2065-1 (one 3x3 matrix).
    image::Image want = dome;
    color::SceneLinearOptions lin;
    lin.exposureStops = 1.0;
    color::SceneLinearTransform(r.colorConfig(), lin).apply(want);
    ASSERT_EQ(back.pixels.size(), want.pixels.size());
    double maxDiff = 0, maxValue = 0;
    // readExr sorts channels by name (A, B, G, R); want is R, G, B, A.
    const std::size_t map[4] = {*back.channelIndex("R"), *back.channelIndex("G"),
                                *back.channelIndex("B"), *back.channelIndex("A")};
    for (int y = 0; y < 32; ++y)
        for (int x = 0; x < 32; ++x)
            for (std::size_t c = 0; c < 4; ++c) {
                maxDiff = std::max(maxDiff, std::abs(double(back.at(x, y, map[c])) - double(want.at(x, y, c))));
                maxValue = std::max(maxValue, std::abs(double(want.at(x, y, c))));
            }
    EXPECT_GT(maxValue, 0.0) << "the star lights the dust";
    EXPECT_EQ(maxDiff, 0.0) << "float EXR: bit-exact";
    EXPECT_EQ(a.strings[k_stampShow], "tiny");
    EXPECT_EQ(a.ints[k_stampFrame], 2);
    EXPECT_FLOAT_EQ(a.floats[k_stampTime], 0.2f);
    EXPECT_EQ(a.strings[k_stampQuality], "draft");
    EXPECT_EQ(a.strings[k_stampColorspace], "ACES2065-1");
    EXPECT_EQ(a.strings[k_stampShowHash].size(), 16u);
    EXPECT_NE(a.strings[k_stampParameters].find("\"frame\": 2"), std::string::npos)
        << a.strings[k_stampParameters];
    ASSERT_TRUE(a.chromaticities);
    EXPECT_NEAR(a.chromaticities->white[0], 0.32168, 1e-5);  // ACES white point (SMPTE ST 2065-1)
}

TEST_F(Pipeline, ResumeRedoesOnlyMissingAndBrokenFrames) {
    const timeline::Show s = show();
    RenderOptions o = options();
    o.frames = {{0, 2}};
    SequenceReport r = renderSequence(s, o);
    EXPECT_EQ(r.rendered, (std::vector<std::int64_t>{0, 1, 2}));
    EXPECT_FALSE(r.interrupted);
    for (std::int64_t f : {0, 1, 2})
        EXPECT_EQ(inspectFrameFiles(r.layout, expectedFrame(s, o.output, f)).state, FrameState::Complete);

    fs::resize_file(r.layout.frameFile(1, scene::ImageFormat::Exr), 100);  // a damaged frame
    fs::remove(r.layout.frameFile(2, scene::ImageFormat::Png));            // a missing preview
    o.resume = true;
    o.frames = {};  // the whole show: frame 3 was never rendered
    r = renderSequence(s, o);
    EXPECT_EQ(r.skipped, (std::vector<std::int64_t>{0}));
    EXPECT_EQ(r.redone, (std::vector<std::int64_t>{1}));
    EXPECT_EQ(r.rendered, (std::vector<std::int64_t>{1, 2, 3}));
    for (std::int64_t f : {0, 1, 2, 3})
        EXPECT_EQ(inspectFrameFiles(r.layout, expectedFrame(s, o.output, f)).state, FrameState::Complete);

    o.output.quality = scene::QualityPreset::Preview;  // another quality: every frame again
    o.frames = {{0, 0}};
    r = renderSequence(s, o);
    EXPECT_EQ(r.rendered, (std::vector<std::int64_t>{0}));
}

TEST_F(Pipeline, AStopEndsTheRunAfterTheCurrentFrameWithNoPartialFile) {
    const timeline::Show s = show();
    RenderOptions o = options();
    o.contactSheet = true;
    o.onFrameDone = [](std::int64_t frame, const FrameTimings&) {
        if (frame == 1) requestStop();  // as SIGINT does, during frame 1
    };
    const SequenceReport r = renderSequence(s, o);
    EXPECT_TRUE(r.interrupted);
    EXPECT_EQ(r.rendered, (std::vector<std::int64_t>{0, 1}));
    EXPECT_TRUE(r.contactSheet.empty()) << "no contact sheet of an unfinished sequence";
    EXPECT_FALSE(fs::exists(r.layout.frameFile(2, scene::ImageFormat::Exr)));
    EXPECT_EQ(temporaries(), 0);
    EXPECT_EQ(inspectFrameFiles(r.layout, expectedFrame(s, o.output, 1)).state, FrameState::Complete);
}

TEST_F(Pipeline, TheContactSheetHasEveryFrame) {
    const timeline::Show s = show();
    RenderOptions o = options();
    o.contactSheet = true;
    const SequenceReport r = renderSequence(s, o);
    ASSERT_FALSE(r.contactSheet.empty());
    const image::Image sheet = image::readPng(r.contactSheet);
    // 4 frames: 2 x 2 thumbnails of 32 pixels (the frame size caps them) with 2-pixel gaps.
    EXPECT_EQ(sheet.width, 2 * 34 + 2);
    EXPECT_EQ(sheet.height, 2 * 34 + 2);
    // Resuming with everything complete still writes the sheet, from the PNG previews.
    RenderOptions again = o;
    again.resume = true;
    fs::remove(r.contactSheet);
    const SequenceReport r2 = renderSequence(s, again);
    EXPECT_TRUE(r2.rendered.empty());
    EXPECT_TRUE(fs::exists(r2.contactSheet));
}

}  // namespace
}  // namespace dustdome::sequence
