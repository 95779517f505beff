// The frame pipeline and `dustdome render`'s sequence logic on a tiny show, with the GL
// ray-caster (llvmpipe here): delivery colour, stamps, --resume, stopping, and that across frames
// of a show only what changed is uploaded or recomputed (issue 7 item 5).
#include "dustdome/sequence/frame_renderer.h"
#include "dustdome/sequence/frames.h"
#include "dustdome/sequence/sequence.h"

#include "dustdome/color/processors.h"
#include "dustdome/fisheye/domemaster.h"
#include "dustdome/fisheye/domemaster_rays.h"
#include "dustdome/fisheye/gpu_resample.h"
#include "dustdome/render/scene_preparer.h"
#include "dustdome/render/sky_image.h"
#include "dustdome/image/display.h"
#include "dustdome/sky/sky.h"
#include "dustdome/image/exr.h"
#include "dustdome/image/jpeg.h"
#include "dustdome/image/png.h"
#include "dustdome/image/tiff.h"
#include "dustdome/timeline/show.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <functional>
#include <cmath>
#include <numbers>
#include <optional>

#include <glm/geometric.hpp>
#include <glm/matrix.hpp>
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

// The GPU pipeline (a GL test: no CPU fallback) with small tables and faces of faceSize texels
// (0: full resolution for the dome).
FrameRendererOptions rendererOptions(int faceSize) {
    FrameRendererOptions o;
    o.faceSize = faceSize;
    o.tableParams = smallTables();
    return o;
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
    FrameRenderer r(rendererOptions(16));
    scene::SceneState state;
    s.evaluateFrame(0, state);
    // The object-space source by name (the default is the hierarchy): its solves are counted.
    const auto objectSpace = [](scene::SceneState& st) { st.multipleScattering = scene::MultipleScattering::Object; };
    objectSpace(state);
    r.render(state);
    const render::PrepareStats prep = r.prepareStats();
    const std::optional<render::GpuRenderStats> gpu = r.gpuStats();
    for (std::int64_t f = 1; f <= 3; ++f) {
        s.evaluateFrame(f, state);
        objectSpace(state);
        r.render(state);
    }
    EXPECT_EQ(r.prepareStats().dustBuilds, prep.dustBuilds);
    EXPECT_EQ(r.prepareStats().illuminationBuilds, prep.illuminationBuilds);
    EXPECT_EQ(r.prepareStats().tableBuilds, prep.tableBuilds);
    // The exception, stated (docs/performance.md "Multiple scattering"): the object-space
    // multiple scattering depends on the density scale and R_V, which this show animates, so it
    // is solved again each frame (0.2 s at draft); the camera alone would not, and the star's
    // animated luminosity alone would cost only the sum of the stars' solutions.
    EXPECT_EQ(r.prepareStats().multipleScatteringSolves, prep.multipleScatteringSolves + 3);
    ASSERT_TRUE(r.usesGpu()) << "this test checks the GPU uploads; it needs a GL context";
    EXPECT_EQ(r.gpuStats()->volumeUploads, gpu->volumeUploads);
    EXPECT_EQ(r.gpuStats()->depthUploads, gpu->depthUploads);
    EXPECT_EQ(r.gpuStats()->tableUploads, gpu->tableUploads);
    EXPECT_GT(r.gpuStats()->dispatches, gpu->dispatches) << "the rays are cast again";
}

TEST_F(Pipeline, TheExrIsTheDomeInTheDeliverySpaceWithExposureAndStamps) {
    const timeline::Show s = show();
    FrameRenderer r(rendererOptions(16));
    const scene::SceneState state = s.evaluateFrame(2);
    const image::Image dome = r.render(state);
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
    EXPECT_EQ(a.strings[k_stampView], "dome");
    ASSERT_TRUE(r.usesGpu()) << "a GL test: the GPU must have rendered it";
    EXPECT_EQ(a.strings[k_stampRenderer], r.rendererName());
    EXPECT_NE(a.strings[k_stampRenderer], "cpu");
    EXPECT_EQ(a.strings[k_stampShowHash].size(), 16u);
    EXPECT_NE(a.strings[k_stampParameters].find("\"frame\": 2"), std::string::npos)
        << a.strings[k_stampParameters];
    ASSERT_TRUE(a.chromaticities);
    EXPECT_NEAR(a.chromaticities->white[0], 0.32168, 1e-5);  // ACES white point (SMPTE ST 2065-1)
}

TEST_F(Pipeline, PngPreviewsAreOpaqueBlackOutsideTheDomeAndTheExrKeepsAlphaZero) {
    // Issue 22: PNG corners were transparent, so viewers showed them white. The PNG is the
    // frame over black in the working space, then the display transform (8 bits, dithered);
    // the EXR keeps the frame's coverage as alpha.
    const timeline::Show s = show();
    FrameRenderer r(rendererOptions(16));
    const scene::SceneState state = s.evaluateFrame(2);
    const image::Image dome = r.render(state);
    FrameFiles files;
    files.exr = dir / "opaque.exr";
    files.png = dir / "opaque.png";
    image::Image preview;
    r.deliver(state, dome, files, nullptr, &preview);
    const image::Image png = image::readPng(files.png);
    ASSERT_EQ(png.channels, (std::vector<std::string>{"R", "G", "B", "A"}));
    const image::Image exr = image::readExr(files.exr);
    const std::size_t exrAlpha = *exr.channelIndex("A");
    for (const auto& [x, y] : {std::pair{0, 0}, {31, 0}, {0, 31}, {31, 31}}) {
        EXPECT_EQ(png.at(x, y, 3), 1.0f) << "corner " << x << "," << y << " is opaque";
        for (std::size_t c = 0; c < 3; ++c) EXPECT_EQ(png.at(x, y, c), 0.0f) << "and black";
        EXPECT_EQ(exr.at(x, y, exrAlpha), 0.0f) << "the EXR keeps alpha 0 outside the circle";
    }
    // Every pixel opaque, and the colour the opaque preview's within the dither's bound
    // (±1 LSB of TPDF plus ½ of rounding).
    double peak = 0;
    for (int y = 0; y < 32; ++y)
        for (int x = 0; x < 32; ++x) {
            ASSERT_EQ(png.at(x, y, 3), 1.0f);
            ASSERT_EQ(preview.at(x, y, 3), 1.0f);
            for (std::size_t c = 0; c < 3; ++c) {
                const float want = std::clamp(preview.at(x, y, c), 0.0f, 1.0f);
                ASSERT_NEAR(png.at(x, y, c), want, 1.5f / 255.0f + 1e-6f) << x << "," << y;
                peak = std::max(peak, double(want));
            }
        }
    EXPECT_GT(peak, 0.05) << "the frame shows something";
    // The rim is blended over black in linear light: the preview of a rim pixel is the display
    // transform of the premultiplied colour (not of the un-premultiplied one times alpha).
    image::Image opaque = dome;
    for (int y = 0; y < 32; ++y)
        for (int x = 0; x < 32; ++x) opaque.at(x, y, 3) = 1.0f;
    image::Image want = r.preview(state, opaque);
    image::blackOutsideCoverage(want, dome);  // exactly 0 where the frame has no coverage
    EXPECT_EQ(want.pixels, preview.pixels);
}

TEST_F(Pipeline, EveryDeliveryFormatHoldsThePreviewAndItsStamps) {
    // Issue 20 item 6: 16-bit PNG and TIFF, 8-bit TIFF and JPEG besides the EXR, the same
    // display-referred pixels in each (within each format's quantization), stamped so that
    // --resume can check them.
    const timeline::Show s = show();
    FrameRenderer r(rendererOptions(16));
    const scene::SceneState state = s.evaluateFrame(2);
    const image::Image dome = r.render(state);
    FrameFiles files;
    files.png = dir / "all.png";
    files.tiff = dir / "all.tif";
    files.jpeg = dir / "all.jpg";
    files.pngBits = 16;
    files.tiffBits = 8;
    image::Image preview;
    r.deliver(state, dome, files, nullptr, &preview);
    const image::Image png = image::readPng(files.png);
    image::TiffInfo tiffInfo;
    const image::Image tiff = image::readTiff(files.tiff, &tiffInfo);
    image::JpegInfo jpegInfo;
    const image::Image jpeg = image::readJpeg(files.jpeg, &jpegInfo);
    EXPECT_EQ(tiffInfo.bitDepth, 8);
    ASSERT_EQ(jpeg.channels, (std::vector<std::string>{"R", "G", "B"}));
    double jpegError = 0, peak = 0;
    for (int y = 0; y < 32; ++y)
        for (int x = 0; x < 32; ++x)
            for (std::size_t c = 0; c < 3; ++c) {
                const float want = std::clamp(preview.at(x, y, c), 0.0f, 1.0f);
                ASSERT_NEAR(png.at(x, y, c), want, 0.5f / 65535.0f + 1e-6f);  // 16 bits: rounded
                ASSERT_NEAR(tiff.at(x, y, c), want, 1.5f / 255.0f + 1e-6f);   // 8 bits: dithered
                jpegError = std::max(jpegError, std::abs(double(jpeg.at(x, y, c)) - double(want)));
                peak = std::max(peak, double(want));
            }
    EXPECT_GT(peak, 0.05);
    // JPEG's DCT quantization at quality 95 on a 32² frame with a star: a few steps at the star.
    EXPECT_LT(jpegError * 255.0, 12.0);
    for (const auto& [x, y] : {std::pair{0, 0}, {31, 31}})
        for (std::size_t c = 0; c < 3; ++c) EXPECT_EQ(jpeg.at(x, y, c), 0.0f) << "black corners";
    // The stamps, and the resume check accepts each file.
    for (const std::string& text : {tiffInfo.description, jpegInfo.comment}) {
        const std::map<std::string, std::string> stamps = stampsFromText(text);
        EXPECT_EQ(stamps.at(k_stampFrame), "2");
        EXPECT_EQ(stamps.at(k_stampShow), "tiny");
        EXPECT_EQ(stamps.at(k_stampQuality), "draft");
    }
    ExpectedFrame e = expectedFrame(s, {}, 2);
    e.size = 32;
    e.parameters = stampedParameters(state, 32, scene::QualityPreset::Draft);
    e.pngBits = 16;
    e.tiffBits = 8;
    for (const fs::path& p : {files.png, files.tiff, files.jpeg})
        EXPECT_EQ(inspectFrame(p, e).state, FrameState::Complete) << inspectFrame(p, e).reason;
}

// Largest absolute difference and the largest value of `a`, over R, G, B (A too when both have it).
struct Difference {
    double max = 0, peak = 0;
};
Difference difference(const image::Image& a, const image::Image& b) {
    EXPECT_EQ(a.width, b.width);
    EXPECT_EQ(a.height, b.height);
    Difference d;
    const std::size_t channels = std::min(a.channelCount(), b.channelCount());
    for (int y = 0; y < std::min(a.height, b.height); ++y)
        for (int x = 0; x < std::min(a.width, b.width); ++x)
            for (std::size_t c = 0; c < channels; ++c) {
                d.max = std::max(d.max, std::abs(double(a.at(x, y, c)) - double(b.at(x, y, c))));
                d.peak = std::max(d.peak, std::abs(double(a.at(x, y, c))));
            }
    return d;
}

TEST_F(Pipeline, EveryViewShowsTheSamePixelsAtFinalWithMultires) {
    // Issue 17: `still --view perspective|cube` once used the preset's fixed multires levels
    // while the dome path applied the automatic rule, and the dome's faces were rendered only
    // over the texels the dome samples, so that the multires filters read zeros at their edges.
    // One frame of a dense nebula at final, where the rule keeps 2 of the preset's 3 levels:
    //  - the domemaster is the resampling of the cube view's whole faces, exactly;
    //  - a 90° square perspective image is the cube's front face (-z, mirrored left to right by
    //    GL's cube-map convention) to float rounding.
    scene::SceneState state =
        timeline::Show::load(fs::path(DUSTDOME_SOURCE_DIR) / "preview/tests/data/dense.yaml").evaluateFrame(4);
    state.dome.tiltDeg = 0.0;  // the front face looks where the camera looks
    state.camera.perspectiveFovDeg = 90.0;
    // The dust only: the stars are drawn on each view's final image with a point-spread function
    // of angle (render/star_image.h), so the domemaster's star is not its cube faces' resampled.
    FrameRenderer r(rendererOptions(64));
    ASSERT_EQ(r.quality(state), scene::QualityPreset::Final);
    FrameRequest domeView;
    domeView.drawStars = false;
    const image::Image dome = r.render(state, domeView);
    const int levels = r.marchSettings().multiresLevels;
    EXPECT_EQ(levels, 2) << "the test needs the rule to keep some but not all of final's levels";
    FrameRequest cubeView;
    cubeView.drawStars = false;
    cubeView.view = FrameView::Cube;
    const image::Image strip = r.render(state, cubeView);
    EXPECT_EQ(r.marchSettings().multiresLevels, levels);
    ASSERT_EQ(strip.width, 6 * 64);
    FrameRequest perspectiveView;
    perspectiveView.drawStars = false;
    perspectiveView.view = FrameView::Perspective;
    perspectiveView.width = perspectiveView.height = 64;
    const image::Image perspective = r.render(state, perspectiveView);
    EXPECT_EQ(r.marchSettings().multiresLevels, levels);

    image::CubeMap cube(64, {"R", "G", "B", "A"});
    for (int f = 0; f < 6; ++f)
        for (int y = 0; y < 64; ++y)
            for (int x = 0; x < 64; ++x)
                for (std::size_t c = 0; c < 4; ++c) cube.faces[std::size_t(f)].at(x, y, c) = strip.at(64 * f + x, y, c);
    const fisheye::DomemasterSpec spec{state.dome.size, state.dome.fovDeg, 0.0};
    const gl::Texture texture = fisheye::uploadCubeMap(cube);
    const image::Image resampled = fisheye::GpuResampler().resample(texture.id(), spec);
    const Difference d = difference(dome, resampled);
    EXPECT_GT(d.peak, 0.01);
    EXPECT_EQ(d.max, 0.0) << "the dome is not the resampled cube view (peak " << d.peak << ")";

    image::Image front(64, 64, {"R", "G", "B"});
    const image::Image& minusZ = cube.face(image::CubeFace::NegZ);
    for (int y = 0; y < 64; ++y)
        for (int x = 0; x < 64; ++x)
            for (std::size_t c = 0; c < 3; ++c) front.at(x, y, c) = minusZ.at(63 - x, y, c);
    const Difference p = difference(perspective, front);
    EXPECT_GT(p.peak, 0.01);
    // The same rays up to the last bit of their directions (two matrices that are one in exact
    // arithmetic), each march a sum of ~10³ float steps: 1e-5 of the peak.
    EXPECT_LE(p.max, 1e-5 * p.peak) << "the perspective image is not the cube's front face";
}

TEST_F(Pipeline, TheKeptCubeTextureHoldsOnlyTheFramesOwnFaces) {
    // The dome's faces are written into one cube texture that the renderer keeps between frames
    // (issue 19 item 5): a frame after others of another face size (a coarse level: the texture
    // made again) or another FOV (other kept rectangles: cleared) is the frame a new renderer
    // makes, pixel for pixel. Not tested: the clearing itself, which the resampler does not
    // show (it samples within the kept rectangles; with the clear left out this test passes).
    scene::SceneState full = show().evaluateFrame(2);
    scene::SceneState narrow = full;
    narrow.dome.fovDeg = 120.0;
    FrameRequest coarse;
    coarse.coarseLevel = 1;
    FrameRenderer kept(rendererOptions(32));
    (void)kept.render(full);
    const image::Image keptCoarse = kept.render(full, coarse);
    const image::Image keptNarrow = kept.render(narrow);
    const image::Image keptFull = kept.render(full);
    const Difference c = difference(keptCoarse, FrameRenderer(rendererOptions(32)).render(full, coarse));
    const Difference n = difference(keptNarrow, FrameRenderer(rendererOptions(32)).render(narrow));
    const Difference f = difference(keptFull, FrameRenderer(rendererOptions(32)).render(full));
    EXPECT_GT(c.peak, 0.0);
    EXPECT_GT(n.peak, 0.0);
    EXPECT_EQ(c.max, 0.0) << "after a full-size frame";
    EXPECT_EQ(n.max, 0.0) << "after a 180 degree frame";
    EXPECT_EQ(f.max, 0.0) << "after a 120 degree frame";
}

TEST_F(Pipeline, TheShowsExactSourceKeyIsTheExactSourceOption) {
    // quality.source: exact (issue 19 item 4) renders what --exact-source renders, pixel for
    // pixel, and not what the lit volume renders.
    std::string text = k_show;
    text.replace(text.find("quality: {preset: draft}"), 24, "quality: {preset: draft, source: exact}");
    const scene::SceneState exact = timeline::Show::parse(text, "tiny.yaml", dir).evaluateFrame(2);
    const scene::SceneState lit = show().evaluateFrame(2);
    ASSERT_TRUE(exact.exactSource);
    FrameRendererOptions o = rendererOptions(32);
    const image::Image byKey = FrameRenderer(o).render(exact);
    const image::Image litFrame = FrameRenderer(o).render(lit);
    o.exactSource = true;
    const image::Image byOption = FrameRenderer(o).render(lit);
    EXPECT_EQ(difference(byKey, byOption).max, 0.0);
    const Difference d = difference(byKey, litFrame);
    EXPECT_GT(d.max, 0.0) << "the lit volume differs from the exact source by its interpolation";
}

TEST_F(Pipeline, TheStarIsDrawnWhereTheDomemasterGeometryPutsIt) {
    // The star's image on the delivered frame: the brightest pixel of a 96² domemaster lies
    // within a pixel of where fisheye::domeToImage puts the star's direction (camera-local, then
    // dome space by the tilt), away from the frame's centre.
    const timeline::Show s = show();
    scene::SceneState state = s.evaluateFrame(0);
    state.dome.size = 96;
    state.stars[0].luminosity = 1e4;  // its point image outshines the dust it lights
    FrameRenderer r(rendererOptions(0));
    const image::Image dome = r.render(state);
    const render::RenderCamera camera = render::renderCamera(state.camera);
    const fisheye::DomemasterSpec spec{96, state.dome.fovDeg, state.dome.tiltDeg};
    const glm::dvec3 local = glm::transpose(camera.orientation) * (state.stars[0].position - camera.position);
    const std::optional<glm::dvec2> p = fisheye::domeToImage(spec, fisheye::domeFromCamera(spec) * local);
    ASSERT_TRUE(p.has_value());
    EXPECT_GT(glm::length(*p - glm::dvec2(48.0)), 10.0) << "the star should not sit at the zenith";
    int bx = 0, by = 0;
    float best = -1.0f;
    for (int y = 0; y < 96; ++y)
        for (int x = 0; x < 96; ++x)
            if (dome.at(x, y, 1) > best) {
                best = dome.at(x, y, 1);
                bx = x;
                by = y;
            }
    EXPECT_LE(std::abs(bx + 0.5 - p->x), 1.0) << "star at " << p->x << ", " << p->y;
    EXPECT_LE(std::abs(by + 0.5 - p->y), 1.0) << "star at " << p->x << ", " << p->y;
}

TEST_F(Pipeline, AStarKeepsItsFluxOnACubeCornerAnEdgeAndAFaceCentre) {
    // Issue 22 item 3: the dome made from cube faces drew each star on the faces, a Gaussian in
    // face pixels resampled, so a star in a cube corner's direction kept 71% of its light. The
    // stars are now drawn on the domemaster itself: the frame's Σ ΔL_V Ω (with stars minus
    // without, the dust's light cancels) is the star's flux Φ_V/(4π d²) within 1% (the
    // normalization is exact; what is left is the float frame's rounding) for a star toward a
    // corner, an edge and the centre of a face of the cube (dome space is the cube's frame), by
    // both dome paths. The star is 1 pc from the camera, on the camera's side of the dust box
    // (z ≥ 2 > 1), so nothing dims it.
    const timeline::Show s = show();
    scene::SceneState state = s.evaluateFrame(0);
    state.dome.size = 256;
    const render::RenderCamera camera = render::renderCamera(state.camera);
    const fisheye::DomemasterSpec spec{256, state.dome.fovDeg, state.dome.tiltDeg};
    const render::View dome = fisheye::domemasterView(camera, spec);
    const glm::dmat3 cubeToCamera = glm::transpose(fisheye::domeFromCamera(spec));
    FrameRequest noStars;
    noStars.drawStars = false;
    for (const DomePath path : {DomePath::CubeFaces, DomePath::Direct}) {
        FrameRendererOptions o = rendererOptions(0);
        o.domePath = path;
        FrameRenderer r(o);
        for (const glm::dvec3 cube : {glm::dvec3(1, 1, 1), glm::dvec3(-1, 1, -1), glm::dvec3(1, 1, 0),
                                      glm::dvec3(0, 1, -1), glm::dvec3(0, 1, 0)}) {
            state.stars[0].position = camera.position + camera.orientation * (cubeToCamera * glm::normalize(cube));
            const image::Image with = r.render(state);
            const image::Image without = r.render(state, noStars);
            ASSERT_EQ(with.width, 256);
            double flux = 0.0;
            for (int y = 0; y < 256; ++y)
                for (int x = 0; x < 256; ++x)
                    flux += double(with.at(x, y, 1) - without.at(x, y, 1)) * dome.pixelSolidAngle(x, y);
            // Φ_V is the luminosity: starColor's V channel is 1 (optics/star_color.h); d = 1 pc.
            const double expected = state.stars[0].luminosity / (4.0 * std::numbers::pi);
            EXPECT_NEAR(flux, expected, 0.01 * expected)
                << (path == DomePath::Direct ? "direct" : "cube faces") << ", toward cube (" << cube.x << ", "
                << cube.y << ", " << cube.z << ")";
        }
    }
}

TEST_F(Pipeline, NewDustInPlaceOfTheOldIsWhatTheNextFrameShows) {
    // Issue 17 item 3, end to end: the preparer frees the old dust before it builds the next, so
    // the allocator may put the new grids where the old were; the GPU must not show the old
    // textures. A, B, A: the third frame is the first, pixel for pixel, and B differs.
    const timeline::Show s = show();
    FrameRenderer r(rendererOptions(16));
    scene::SceneState a = s.evaluateFrame(1), b = a;
    b.nebula.dust.generator.seed = a.nebula.dust.generator.seed + 1;
    const image::Image first = r.render(a);
    const image::Image other = r.render(b);
    const image::Image again = r.render(a);
    EXPECT_GT(difference(first, other).max, 1e-4 * difference(first, other).peak);
    EXPECT_EQ(difference(first, again).max, 0.0);
    EXPECT_EQ(r.prepareStats().dustBuilds, 3);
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
    // 4 frames: 2 x 2 thumbnails of 32 pixels (the frame size caps them) with 2-pixel gaps,
    // each with its 10-pixel caption strip (frame and time, issue 20 item 7).
    EXPECT_EQ(sheet.width, 2 * 34 + 2);
    EXPECT_EQ(sheet.height, 2 * (34 + 10) + 2);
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

namespace dustdome::sequence {
namespace {

// Issue 23: the catalog's stars come through the frame pipeline on both dome paths (drawn on the
// domemaster after resampling, or on the direct fisheye) and on a perspective view, with their
// V flux: the frame's Σ ΔL_V Ω (sky minus no sky; the dust's light cancels) is the same by both
// dome paths within 1% (the float frame's rounding; docs/sky.md), and it is the catalog's flux
// above the horizon within the 2% that the stars cut by the rim take with them.
TEST_F(Pipeline, TheSkysCatalogStarsKeepTheirFluxOnEveryDomePath) {
    const timeline::Show s = show();
    scene::SceneState state = s.evaluateFrame(0);
    state.dome.size = 256;
    state.dome.tiltDeg = -90;  // the camera's forward (to the dust) at the nadir: no dust in view
    state.stars.clear();
    scene::SceneState withSky = state;
    withSky.sky.catalog = scene::SkyCatalog::Builtin;
    withSky.sky.magnitudeLimit = 2.0;
    withSky.sky.raDeg = 84.104, withSky.sky.decDeg = -6.716;
    // The expected flux: the catalog's stars whose footprint (4°) lies inside the dome.
    const render::RenderCamera camera = render::renderCamera(state.camera);
    const fisheye::DomemasterSpec spec{256, state.dome.fovDeg, state.dome.tiltDeg};
    const render::View dome = fisheye::domemasterView(camera, spec);
    const glm::dvec3 zenith = camera.orientation * (glm::transpose(fisheye::domeFromCamera(spec)) * glm::dvec3(0, 1, 0));
    double inside = 0.0, rim = 0.0;
    // The frame holds the sky at its own exposure (0 here), divided by the camera's (docs/sky.md
    // "Exposure").
    const double gain = render::skyFluxGain(sky::fluxFromMagnitude(0.0), 0.0, scene::appliedExposure(state.camera));
    for (const sky::SkyPoint& p : sky::skyPoints(sky::StarCatalog::builtin(), 2.0, gain, 84.104 * std::numbers::pi / 180,
                                                 -6.716 * std::numbers::pi / 180)) {
        const double elevation = std::asin(std::clamp(glm::dot(p.direction, zenith), -1.0, 1.0)) * 180 / std::numbers::pi;
        if (elevation > 4.0) inside += p.flux.g;
        else if (elevation > -4.0) rim += p.flux.g;
    }
    ASSERT_GT(inside, 0.0);
    std::vector<double> flux;
    for (const DomePath path : {DomePath::CubeFaces, DomePath::Direct}) {
        FrameRendererOptions o = rendererOptions(0);
        o.domePath = path;
        FrameRenderer r(o);
        const image::Image with = r.render(withSky), without = r.render(state);
        double f = 0.0;
        for (int y = 0; y < 256; ++y)
            for (int x = 0; x < 256; ++x) f += double(with.at(x, y, 1) - without.at(x, y, 1)) * dome.pixelSolidAngle(x, y);
        EXPECT_GE(f, 0.99 * inside) << (path == DomePath::Direct ? "direct" : "cube faces");
        EXPECT_LE(f, 1.01 * (inside + rim)) << (path == DomePath::Direct ? "direct" : "cube faces");
        flux.push_back(f);
    }
    EXPECT_NEAR(flux[0], flux[1], 0.01 * flux[1]);
    // A perspective view (toward the dust) shows catalog stars too.
    FrameRenderer r(rendererOptions(0));
    FrameRequest perspective;
    perspective.view = FrameView::Perspective;
    perspective.width = perspective.height = 64;
    const image::Image p = r.render(withSky, perspective), q = r.render(state, perspective);
    double diff = 0.0;
    for (int y = 0; y < 64; ++y)
        for (int x = 0; x < 64; ++x) diff += double(p.at(x, y, 1) - q.at(x, y, 1));
    EXPECT_NE(diff, 0.0);
}

// Issue 22 item 1, the sky's part: the sky has its own exposure. The frame's radiance times
// 2^(camera's applied exposure) is what the display shows; the sky's part of it (sky minus no
// sky) is the same whatever the camera's exposure, to the float frame's rounding, and doubles with
// sky.exposure + 1: its flux exactly (Sirius alone, at the zenith, its whole footprint inside:
// the flux is exact by construction, render/star_image.h), each pixel within what the glare's cut
// moves between core and glare (h of the flux, and the core's normalization over 3σ to 9σ,
// 1 − e^(−4.5) of it), since one more stop draws the glare farther (docs/sky.md "Drawing").
TEST_F(Pipeline, TheSkyHasItsOwnExposureWhateverTheCameras) {
    const timeline::Show s = show();
    scene::SceneState base = s.evaluateFrame(0);
    base.dome.size = 256;
    base.dome.tiltDeg = -90;  // the camera's forward at the nadir: the zenith looks back, along +Z
    base.stars.clear();
    base.camera.metering = scene::Metering::Off;
    base.sky.catalog = scene::SkyCatalog::Builtin;
    base.sky.magnitudeLimit = -1.0;  // Sirius (V = −1.46) alone
    // Sirius (RA 101.287°, Dec −16.716°) along world +Z: the sky direction on −Z is its antipode.
    base.sky.raDeg = 281.287, base.sky.decDeg = 16.716;
    const fisheye::DomemasterSpec spec{256, base.dome.fovDeg, base.dome.tiltDeg};
    const render::View dome = fisheye::domemasterView(render::renderCamera(base.camera), spec);
    FrameRenderer r(rendererOptions(0));
    // The sky's part of the displayed frame (exposure applied) at camera and sky exposures.
    auto skyPart = [&](double camera, double skyStops) {
        scene::SceneState with = base, without = base;
        with.camera.exposure = without.camera.exposure = camera;
        with.sky.exposureStops = skyStops;
        without.sky.catalog = scene::SkyCatalog::None;
        const image::Image a = r.render(with), b = r.render(without);
        image::Image d(256, 256, {"R", "G", "B"});
        for (int y = 0; y < 256; ++y)
            for (int x = 0; x < 256; ++x)
                for (std::size_t c = 0; c < 3; ++c)
                    d.at(x, y, c) = float(std::exp2(camera) * (double(a.at(x, y, c)) - double(b.at(x, y, c))));
        return d;
    };
    auto flux = [&](const image::Image& img) {
        double f = 0.0;
        for (int y = 0; y < 256; ++y)
            for (int x = 0; x < 256; ++x) f += double(img.at(x, y, 1)) * dome.pixelSolidAngle(x, y);
        return f;
    };
    const image::Image one = skyPart(1.0, 0.0), brighterCamera = skyPart(3.0, 0.0), brighterSky = skyPart(1.0, 1.0);
    // The expected flux: Sirius's, at the sky's exposure 0.
    const std::vector<sky::SkyPoint> sirius = sky::skyPoints(
        sky::StarCatalog::builtin(), -1.0, render::skyFluxGain(sky::fluxFromMagnitude(0.0), 0.0, 0.0),
        base.sky.raDeg * std::numbers::pi / 180, base.sky.decDeg * std::numbers::pi / 180);
    ASSERT_EQ(sirius.size(), 1u);
    EXPECT_NEAR(flux(one), sirius[0].flux.g, 1e-5 * sirius[0].flux.g);
    EXPECT_NEAR(flux(brighterSky), 2.0 * sirius[0].flux.g, 2e-5 * sirius[0].flux.g);
    const double h = render::starPsfConstants().haloFraction;
    const double lo = 2.0 * (1.0 - h) * (1.0 - std::exp(-4.5)), hi = 2.0 / ((1.0 - h) * (1.0 - std::exp(-4.5)));
    float peak = 0.0f;
    int drawn = 0;
    for (int y = 0; y < 256; ++y)
        for (int x = 0; x < 256; ++x)
            for (std::size_t c = 0; c < 3; ++c) {
                const float v = one.at(x, y, c);
                peak = std::max(peak, v);
                // The camera's exposure: the same pixels, to the rounding of the frame's floats
                // (a few units of 2^−24 of the pixels they were taken from).
                const double scale = std::max({std::abs(double(v)), std::abs(double(brighterCamera.at(x, y, c))), 1e-30});
                EXPECT_NEAR(brighterCamera.at(x, y, c), v, 1e-6 * scale) << x << "," << y << "," << c;
                if (v > 0.0f && brighterSky.at(x, y, c) > 0.0f) {
                    ++drawn;
                    const double ratio = double(brighterSky.at(x, y, c)) / double(v);
                    EXPECT_GE(ratio, lo) << x << "," << y << "," << c;
                    EXPECT_LE(ratio, hi) << x << "," << y << "," << c;
                }
                // A stop brighter draws no less of the star.
                if (v > 0.0f) {
                    EXPECT_GT(brighterSky.at(x, y, c), 0.0f) << x << "," << y << "," << c;
                }
            }
    EXPECT_GT(drawn, 9);
    EXPECT_GT(peak, 0.0f);
}

// The show's star and the sky's stars add on the domemaster made from cube faces (drawn after
// resampling into the GPU resampler's buffer, whose rows are read back once, in a window grown
// from the star's rows to the sky's: FrameRenderer's addDomeStars): (star and sky) − star equals
// sky − neither in every pixel, to the float frame's rounding (a few units of 2^−24 of the values).
TEST_F(Pipeline, TheShowsStarAndTheSkyAddOnTheDomemaster) {
    const timeline::Show s = show();
    scene::SceneState none = s.evaluateFrame(0);
    none.dome.size = 128;
    none.stars.clear();
    scene::SceneState star = s.evaluateFrame(0);
    star.dome.size = 128;
    auto withSky = [](scene::SceneState st) {
        st.sky.catalog = scene::SkyCatalog::Builtin;
        st.sky.magnitudeLimit = 3.0;
        st.sky.exposureStops = 4.0;
        return st;
    };
    FrameRendererOptions o = rendererOptions(0);
    o.domePath = DomePath::CubeFaces;
    FrameRenderer r(o);
    ASSERT_TRUE(r.usesGpu()) << "this test checks the GPU resampler's buffer; it needs a GL context";
    const image::Image both = r.render(withSky(star)), starOnly = r.render(star);
    const image::Image skyOnly = r.render(withSky(none)), neither = r.render(none);
    double skyFlux = 0.0, starFlux = 0.0;
    for (int y = 0; y < 128; ++y)
        for (int x = 0; x < 128; ++x)
            for (std::size_t c = 0; c < 3; ++c) {
                const double a = both.at(x, y, c), b = starOnly.at(x, y, c), d = skyOnly.at(x, y, c),
                             e = neither.at(x, y, c);
                EXPECT_NEAR(a - b, d - e, 1e-6 * (std::abs(a) + std::abs(b) + std::abs(d) + std::abs(e)) + 1e-30)
                    << x << "," << y << "," << c;
                skyFlux += d - e;
                starFlux += b - e;
            }
    EXPECT_GT(skyFlux, 0.0);
    EXPECT_GT(starFlux, 0.0);
}

TEST_F(Pipeline, TheStarsDrawnOnTheGpuAreTheCpusOnEveryView) {
    // Issues 19 item 5 and 23 item 5: on every view the stars are drawn on the GPU
    // (render::GpuPointImages): on the cube-face dome path into the resampler's buffer, the frame
    // read back once; on the views that are ray-cast (the direct domemaster, a perspective image,
    // a cube image's faces) into the view's image, its rows uploaded and read back. --cpu-stars
    // draws them on the CPU, the reference. The show's star (its whole glare under the frame's
    // ceiling) and the sky's stars to V = 4 agree pixel by pixel: within 1e-5 of the value plus
    // 1e-3 of the brightest pixel's value (the float angle's bound,
    // fisheye/tests/gpu_point_images_test.cpp), and the stars' flux (the frame minus the frame
    // without stars) within 1e-4 (1e-5 per star, stars the rim or an edge cuts a little more).
    const timeline::Show s = show();
    scene::SceneState state = s.evaluateFrame(0);
    state.dome.size = 512;
    state.sky.catalog = scene::SkyCatalog::Builtin;
    state.sky.magnitudeLimit = 4.0;
    state.sky.exposureStops = 4.0;
    const render::RenderCamera camera = render::renderCamera(state.camera);
    const fisheye::DomemasterSpec spec{512, state.dome.fovDeg, state.dome.tiltDeg};
    struct Case {
        const char* name;
        DomePath path;
        FrameView view;
    };
    for (const Case& k : {Case{"cube-face dome", DomePath::CubeFaces, FrameView::Dome},
                          Case{"direct dome", DomePath::Direct, FrameView::Dome},
                          Case{"perspective", DomePath::CubeFaces, FrameView::Perspective},
                          Case{"cube image", DomePath::CubeFaces, FrameView::Cube}}) {
        SCOPED_TRACE(k.name);
        FrameRendererOptions o = rendererOptions(k.view == FrameView::Cube ? 128 : 0);
        o.domePath = k.path;
        FrameRenderer gpu(o);
        ASSERT_TRUE(gpu.usesGpu()) << "this test checks the GPU's drawing of the stars; it needs a GL context";
        o.cpuStars = true;
        FrameRenderer cpu(o);
        FrameRequest request, noStars;
        request.view = noStars.view = k.view;
        request.width = noStars.width = 400;
        request.height = noStars.height = 300;
        noStars.drawStars = false;
        const image::Image a = gpu.render(state, request), b = cpu.render(state, request),
                           none = gpu.render(state, noStars);
        ASSERT_EQ(a.width, b.width);
        ASSERT_EQ(a.height, b.height);
        // The solid angle of each frame pixel: the domemaster's, the perspective image's, or its
        // cube face's (the faces side by side in CubeFace order).
        std::function<double(int, int)> solidAngle;
        if (k.view == FrameView::Dome) {
            const render::View dome = fisheye::domemasterView(camera, spec);
            solidAngle = [dome](int x, int y) { return dome.pixelSolidAngle(x, y); };
        } else if (k.view == FrameView::Perspective) {
            const render::View p = render::perspectiveView(camera, state.camera.perspectiveFovDeg, 400, 300);
            solidAngle = [p](int x, int y) { return p.pixelSolidAngle(x, y); };
        } else {
            const render::View face = render::cubeFaceView(camera, glm::transpose(fisheye::domeFromCamera(spec)),
                                                           image::CubeFace::PosX, a.height);
            solidAngle = [face](int x, int y) { return face.pixelSolidAngle(x % face.width, y); };
        }
        double brightest = 0.0;
        for (float v : b.pixels) brightest = std::max(brightest, double(v));
        double fa = 0.0, fb = 0.0;
        int differ = 0, outside = 0;
        const std::size_t channels = a.channelCount();
        for (int y = 0; y < a.height; ++y)
            for (int x = 0; x < a.width; ++x) {
                for (std::size_t c = 0; c < channels; ++c) {
                    const double va = a.at(x, y, c), vb = b.at(x, y, c);
                    differ += va != vb ? 1 : 0;
                    if (std::abs(va - vb) > 1e-5 * std::abs(vb) + 1e-3 * brightest && ++outside <= 5)
                        ADD_FAILURE() << x << "," << y << "," << c << ": GPU " << va << ", CPU " << vb;
                }
                fa += double(a.at(x, y, 1) - none.at(x, y, 1)) * solidAngle(x, y);
                fb += double(b.at(x, y, 1) - none.at(x, y, 1)) * solidAngle(x, y);
            }
        EXPECT_EQ(outside, 0);
        EXPECT_GT(fb, 0.0);
        EXPECT_NEAR(fa, fb, 1e-4 * fb);
        EXPECT_GT(differ, 0) << "the two renderers drew the stars by different paths";
    }
}

}  // namespace
}  // namespace dustdome::sequence
