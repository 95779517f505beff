// Progressive refinement (FrameRenderer::begin / refine, the preview's strategy) against the
// blocking render() of the same object: rendering a frame tile by tile, with the margin that
// multires needs, must give the blocking render's pixels exactly (each pixel is the same GPU
// computation), and the previous frame must stay until the last tile is done. Also the quality
// ladder's coarse levels and the direct domemaster path.
#include "dustdome/fisheye/domemaster.h"
#include "dustdome/fisheye/domemaster_rays.h"
#include "dustdome/optics/table_cache.h"
#include "dustdome/render/auto_quality.h"
#include "dustdome/render/gpu_renderer.h"
#include "dustdome/render/scene_preparer.h"
#include "dustdome/sequence/frame_renderer.h"
#include "dustdome/timeline/show.h"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>

namespace dustdome::sequence {
namespace {

const char* k_orbit = "preview/tests/data/orbit.yaml";  // 24³ voxels, one star, dome 64, tilt 30

// A frame of it with paper 000's hierarchy for light scattered more than once: the multires
// levels under test are the hierarchy's (the object-space source takes none).
scene::SceneState orbitFrame(std::int64_t frame) {
    scene::SceneState s = timeline::Show::load(k_orbit).evaluateFrame(frame);
    s.multipleScattering = scene::MultipleScattering::Hierarchy;
    return s;
}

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

// Refines to the end, one tile per call, then the call that finishes the frame; returns the
// number of calls.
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

FrameRendererOptions draft(DomePath path = DomePath::CubeFaces) {
    FrameRendererOptions o;
    o.quality = scene::QualityPreset::Draft;
    o.domePath = path;
    return o;
}

TEST(Refine, TiledDomeFramesAreTheBlockingRendersPixelForPixel) {
    const scene::SceneState state = orbitFrame(7);
    FrameRenderer blocking(draft()), tiled(draft());
    // Without multires every pixel is independent; with 2 levels (a 4-pixel alignment and
    // margin) the levels' box and bilinear filters reach across tile edges.
    for (int levels : {0, 2}) {
        FrameRequest request;
        request.multiresLevels = levels;
        const image::Image expected = blocking.render(state, request);
        ASSERT_GT(sum(expected), 1.0);
        EXPECT_EQ(blocking.marchSettings().multiresLevels, levels);

        // A first frame (coarse) that the refinement must not disturb until it is complete.
        FrameRequest coarse = request;
        coarse.coarseLevel = 2;
        const image::Image first = tiled.render(state, coarse);
        EXPECT_GT(maxDifference(first, expected), 1e-3);
        request.tileSize = 16;
        tiled.begin(state, request);
        const int tiles = tiled.tileCount();
        EXPECT_GT(tiles, 6);  // several tiles per needed face region
        EXPECT_FALSE(tiled.refine(0.0));
        EXPECT_EQ(tiled.tilesDone(), 1);
        EXPECT_EQ(maxDifference(tiled.lastFrame(), first), 0.0);
        EXPECT_EQ(refineToTheEnd(tiled), tiles);  // the other tiles, then the resampling
        EXPECT_EQ(maxDifference(tiled.lastFrame(), expected), 0.0) << "multires " << levels;
    }
}

TEST(Refine, TiledPerspectiveFramesAreTheBlockingRendersAndCanBeAbandoned) {
    const scene::SceneState state = orbitFrame(7);
    FrameRenderer blocking(draft()), tiled(draft());
    FrameRequest request;
    request.view = FrameView::Perspective;
    request.width = 50;
    request.height = 38;
    request.multiresLevels = 1;
    const image::Image expected = blocking.render(state, request);
    ASSERT_EQ(expected.width, 50);
    ASSERT_GT(sum(expected), 1.0);

    request.tileSize = 16;
    tiled.begin(state, request);
    EXPECT_EQ(tiled.tileCount(), 4 * 3);  // 50 x 38 in 16² tiles
    EXPECT_FALSE(tiled.refine(0.0));
    tiled.abandon();
    EXPECT_FALSE(tiled.refining());
    EXPECT_EQ(tiled.tilesDone(), 0);
    tiled.begin(state, request);
    refineToTheEnd(tiled);
    EXPECT_EQ(maxDifference(tiled.lastFrame(), expected), 0.0);
    // A budget long enough for every tile renders them in one call; the next finishes the frame.
    tiled.begin(state, request);
    EXPECT_FALSE(tiled.refine(1e9));
    EXPECT_EQ(tiled.tilesDone(), tiled.tileCount());
    EXPECT_TRUE(tiled.refine(0.0));
    EXPECT_EQ(maxDifference(tiled.lastFrame(), expected), 0.0);
}

TEST(Refine, CoarseLevelsHalveTheImageAndDoubleTheStep) {
    // The preview's quality ladder (FrameRequest::coarseLevel): level k marches 2^k longer steps
    // over 1/2^k of the pixels per axis; a domemaster keeps its size (its faces shrink), never
    // below 16 texels a face.
    const scene::SceneState state = orbitFrame(3);
    FrameRenderer r(draft());
    FrameRequest request;
    request.view = FrameView::Perspective;
    request.width = 64;
    request.height = 40;
    r.render(state, request);
    const double step = r.marchSettings().stepVoxels;
    EXPECT_DOUBLE_EQ(step, render::presetSettings(scene::QualityPreset::Draft).stepVoxels);
    request.coarseLevel = 2;
    const image::Image coarse = r.render(state, request);
    EXPECT_EQ(coarse.width, 16);
    EXPECT_EQ(coarse.height, 10);
    EXPECT_DOUBLE_EQ(r.marchSettings().stepVoxels, 4.0 * step);
    request.view = FrameView::Cube;
    request.coarseLevel = 3;
    EXPECT_EQ(r.render(state, request).height, 16);  // the full faces (41 texels) >> 3, floored at 16
    request.view = FrameView::Dome;
    EXPECT_EQ(r.render(state, request).width, 64);
}

TEST(Refine, AFrameReportsItsFacesAsTheyAreDone) {
    // Progress inside a frame (issue 20 item 4): render() calls onTile after each view's tile,
    // for a dome frame through cube faces the five a 180° dome samples (not the face behind),
    // in order, the last when all are done; with tiles, once per tile.
    const scene::SceneState state = orbitFrame(3);
    FrameRenderer r(draft());
    std::vector<std::pair<int, int>> calls;
    FrameRequest request;
    request.onTile = [&](int done, int total) { calls.emplace_back(done, total); };
    r.render(state, request);
    EXPECT_EQ(calls, (std::vector<std::pair<int, int>>{{1, 5}, {2, 5}, {3, 5}, {4, 5}, {5, 5}}));
    calls.clear();
    request.tileSize = 16;
    r.begin(state, request);
    while (!r.refine(0.0)) {
    }
    ASSERT_FALSE(calls.empty());
    EXPECT_EQ(calls.back().first, calls.back().second);
    EXPECT_EQ(int(calls.size()), calls.back().second);
}

TEST(Refine, DirectDomeFramesAreTheFisheyeRayCastWithTheRimAlphaAndTileExactly) {
    // DomePath::Direct: the domemaster ray-cast through fisheye::domemasterView, premultiplied
    // by the circle's coverage (fisheye::rimAlpha), black with alpha 0 outside; tiled as blocking.
    scene::SceneState state = orbitFrame(7);
    state.dome.size = 48;
    state.dome.tiltDeg = 20.0;
    FrameRenderer blocking(draft(DomePath::Direct)), tiled(draft(DomePath::Direct));
    FrameRequest request;
    request.multiresLevels = 1;
    const image::Image got = blocking.render(state, request);
    ASSERT_EQ(got.width, 48);

    // The same fisheye view on the ray-caster directly, in the pipeline's context, without the
    // stars: the pipeline draws theirs with the frame's glare ceiling (render::PointFootprint),
    // which the bare renderer has no display to set; their flux on both dome paths is
    // Pipeline.AStarKeepsItsFluxOnACubeCornerAnEdgeAndAFaceCentre's.
    FrameRequest nebulaOnly = request;
    nebulaOnly.drawStars = false;
    const image::Image nebula = blocking.render(state, nebulaOnly);
    optics::ScatteringTableCache cache;
    render::ScenePreparer preparer(cache);
    const render::RenderScene& scene = preparer.prepare(state);
    render::MarchSettings settings = render::frameMarchSettings(scene::QualityPreset::Draft, scene, state.camera.position);
    settings.multiresLevels = 1;
    settings.drawStars = false;
    const fisheye::DomemasterSpec dome{48, state.dome.fovDeg, 20.0};
    render::GpuRenderer gpu;
    const image::Image ray = gpu.render(scene, fisheye::domemasterView(render::renderCamera(state.camera), dome), settings);
    double inside = 0;
    for (int y = 0; y < 48; ++y)
        for (int x = 0; x < 48; ++x) {
            const float a = float(fisheye::rimAlpha(dome, {x + 0.5, y + 0.5}));
            ASSERT_EQ(got.at(x, y, 3), a) << x << "," << y;
            ASSERT_EQ(nebula.at(x, y, 3), a) << x << "," << y;
            for (std::size_t c = 0; c < 3; ++c) ASSERT_EQ(nebula.at(x, y, c), a * ray.at(x, y, c)) << x << "," << y;
            inside += double(got.at(x, y, 1));
        }
    EXPECT_GT(inside, 1.0);

    request.tileSize = 16;
    tiled.begin(state, request);
    EXPECT_EQ(tiled.tileCount(), 3 * 3);  // 48² in 16² tiles
    refineToTheEnd(tiled);
    EXPECT_EQ(maxDifference(tiled.lastFrame(), got), 0.0);
    // The ladder: a coarser level scales the domemaster (N · faceSize / full face size).
    request.tileSize = 0;
    request.coarseLevel = 1;
    blocking.render(state, request);
    const int face = fisheye::fullResolutionFaceSize(dome);
    EXPECT_EQ(blocking.width(), int(std::lround(48.0 * std::max(16, face / 2) / face)));
    EXPECT_LT(blocking.width(), 48);
}

}  // namespace
}  // namespace dustdome::sequence
