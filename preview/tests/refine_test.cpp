// Progressive refinement (FrameRenderer::beginDome / beginPerspective / refine) against the
// blocking renders, on a headless context: rendering a frame tile by tile, with the margin that
// multires needs, must give the blocking render's pixels exactly (each pixel is the same GPU
// computation), and the previous frame must stay in the texture until the last tile is done.
#include "dustdome/fisheye/domemaster_rays.h"
#include "dustdome/gl/context.h"
#include "dustdome/optics/table_cache.h"
#include "dustdome/preview/frame_renderer.h"
#include "dustdome/render/gpu_renderer.h"
#include "dustdome/render/scene_preparer.h"
#include "dustdome/render/view.h"
#include "dustdome/timeline/show.h"

#include <gtest/gtest.h>

#include <glm/matrix.hpp>

#include <cmath>
#include <memory>

namespace dustdome::preview {
namespace {

struct Fixture {
    std::unique_ptr<gl::HeadlessContext> ctx = gl::HeadlessContext::create();
    optics::ScatteringTableCache cache;
    render::ScenePreparer preparer{cache};
    timeline::Show show = timeline::Show::load("preview/tests/data/orbit.yaml");
    scene::SceneState state = show.evaluateFrame(7);
};

// Largest absolute difference over all channels; the images must have the same shape.
double maxDifference(const image::Image& a, const image::Image& b) {
    EXPECT_EQ(a.width, b.width);
    EXPECT_EQ(a.height, b.height);
    EXPECT_EQ(a.pixels.size(), b.pixels.size());
    double m = 0;
    for (std::size_t i = 0; i < std::min(a.pixels.size(), b.pixels.size()); ++i)
        m = std::max(m, double(std::abs(a.pixels[i] - b.pixels[i])));
    return m;
}

double sum(const image::Image& img) {
    double s = 0;
    for (float v : img.pixels) s += double(v);
    return s;
}

// Refines to the end, one tile per call, then the call that shows the frame; returns the number
// of calls.
int refineToTheEnd(FrameRenderer& r) {
    int calls = 0;
    while (!r.refine(0.0)) {
        ++calls;
        EXPECT_TRUE(r.refining());
        if (calls > 10000) break;
    }
    EXPECT_FALSE(r.refining());
    return calls + 1;
}

TEST(PreviewRefine, TiledDomeFramesAreTheBlockingRendersPixelForPixel) {
    Fixture f;
    const render::RenderScene& scene = f.preparer.prepare(f.state);
    const render::RenderCamera camera = render::renderCamera(f.state.camera);
    const fisheye::DomemasterSpec dome{64, f.state.dome.fovDeg, f.state.dome.tiltDeg};
    const int face = fisheye::fullResolutionFaceSize(dome);
    // Without multires every pixel is independent; with 2 levels (a 4-pixel alignment and
    // margin) the levels' box and bilinear filters reach across tile edges.
    for (int levels : {0, 2}) {
        render::MarchSettings settings = render::presetSettings(scene::QualityPreset::Draft);
        settings.multiresLevels = levels;
        FrameRenderer blocking, tiled;
        blocking.renderDome(scene, camera, dome, face, settings);
        const image::Image expected = blocking.readBack();
        ASSERT_GT(sum(expected), 1.0);

        // A first frame (coarse) that the refinement must not disturb until it is complete.
        tiled.renderDome(scene, camera, dome, face / 4, settings);
        const image::Image coarse = tiled.readBack();
        EXPECT_GT(maxDifference(coarse, expected), 1e-3);
        tiled.beginDome(scene, camera, dome, face, settings, 16);
        const int tiles = tiled.tileCount();
        EXPECT_GT(tiles, 6);  // several tiles per needed face region
        EXPECT_FALSE(tiled.refine(0.0));
        EXPECT_EQ(tiled.tilesDone(), 1);
        EXPECT_EQ(maxDifference(tiled.readBack(), coarse), 0.0);
        EXPECT_EQ(refineToTheEnd(tiled), tiles);  // the other tiles, then the resampling
        EXPECT_EQ(maxDifference(tiled.readBack(), expected), 0.0) << "multires " << levels;
    }
}

TEST(PreviewRefine, TiledPerspectiveFramesAreTheBlockingRendersAndCanBeAbandoned) {
    Fixture f;
    const render::RenderScene& scene = f.preparer.prepare(f.state);
    const render::RenderCamera camera = render::renderCamera(f.state.camera);
    render::MarchSettings settings = render::presetSettings(scene::QualityPreset::Draft);
    settings.multiresLevels = 1;
    FrameRenderer blocking, tiled;
    blocking.renderPerspective(scene, camera, 60.0, 50, 38, settings);
    const image::Image expected = blocking.readBack();
    ASSERT_GT(sum(expected), 1.0);

    tiled.beginPerspective(scene, camera, 60.0, 50, 38, settings, 16);
    EXPECT_EQ(tiled.tileCount(), 4 * 3);  // 50 x 38 in 16² tiles
    EXPECT_FALSE(tiled.refine(0.0));
    tiled.abandon();
    EXPECT_FALSE(tiled.refining());
    EXPECT_EQ(tiled.tilesDone(), 0);
    tiled.beginPerspective(scene, camera, 60.0, 50, 38, settings, 16);
    refineToTheEnd(tiled);
    EXPECT_EQ(maxDifference(tiled.readBack(), expected), 0.0);
    // A budget long enough for every tile renders them in one call; the next shows the frame.
    tiled.beginPerspective(scene, camera, 60.0, 50, 38, settings, 16);
    EXPECT_FALSE(tiled.refine(1e9));
    EXPECT_EQ(tiled.tilesDone(), tiled.tileCount());
    EXPECT_TRUE(tiled.refine(0.0));
    EXPECT_EQ(maxDifference(tiled.readBack(), expected), 0.0);
}

TEST(PreviewRefine, DirectDomeFramesAreTheFisheyeRayCastWithTheRimAlphaAndTileExactly) {
    // DomePath::Direct: the domemaster ray-cast through render::fisheyeView, premultiplied by the
    // circle's coverage (fisheye::rimAlpha), black with alpha 0 outside; tiled as blocking.
    Fixture f;
    const render::RenderScene& scene = f.preparer.prepare(f.state);
    const render::RenderCamera camera = render::renderCamera(f.state.camera);
    const fisheye::DomemasterSpec dome{48, f.state.dome.fovDeg, 20.0};
    const int face = fisheye::fullResolutionFaceSize(dome);
    render::MarchSettings settings = render::presetSettings(scene::QualityPreset::Draft);
    settings.multiresLevels = 1;
    FrameRenderer blocking, tiled;
    blocking.setDomePath(DomePath::Direct);
    tiled.setDomePath(DomePath::Direct);
    blocking.renderDome(scene, camera, dome, face, settings);
    const image::Image got = blocking.readBack();
    ASSERT_EQ(got.width, 48);

    render::GpuRenderer gpu;
    const render::View view = fisheye::domemasterView(camera, dome);
    const image::Image ray = gpu.render(scene, view, settings);
    double inside = 0;
    for (int y = 0; y < 48; ++y)
        for (int x = 0; x < 48; ++x) {
            const float a = float(fisheye::rimAlpha(dome, {x + 0.5, y + 0.5}));
            ASSERT_EQ(got.at(x, y, 3), a) << x << "," << y;
            for (std::size_t c = 0; c < 3; ++c) ASSERT_EQ(got.at(x, y, c), a * ray.at(x, y, c)) << x << "," << y;
            inside += double(got.at(x, y, 1));
        }
    EXPECT_GT(inside, 1.0);

    tiled.beginDome(scene, camera, dome, face, settings, 16);
    EXPECT_EQ(tiled.tileCount(), 3 * 3);  // 48² in 16² tiles
    refineToTheEnd(tiled);
    EXPECT_EQ(maxDifference(tiled.readBack(), got), 0.0);
    // The ladder: a coarser face size scales the domemaster (N · faceSize / full face size).
    blocking.renderDome(scene, camera, dome, face / 2, settings);
    EXPECT_EQ(blocking.width(), int(std::lround(48.0 * (face / 2) / face)));
    EXPECT_LT(blocking.width(), 48);
}

}  // namespace
}  // namespace dustdome::preview
