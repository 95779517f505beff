// Extremes: the renderer on the CPU (issue 10 item 4): τ per voxel 0 … 1e4, a camera on a star,
// rays grazing edges and corners; finite everywhere, monotone where the physics says so (more
// dust in front of a star dims it, more albedo brightens the scattered light, more multires levels
// only add light, more dust hides more background), and thin dust within tolerance of the exact
// reference. (core/render/tests checks finiteness at a few of these points and GPU/CPU agreement;
// the monotonicity sweeps and the reference comparison are new here.)
#include "dustdome/accuracy/path_tracer.h"
#include "dustdome/render/auto_quality.h"
#include "dustdome/render/cpu_renderer.h"

#include "extremes_scenes.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace dustdome;
using namespace dustdome::render;
using accuracy::testing::allFinite;
using accuracy::testing::makeScene;

namespace {
const volumes::Box& k_box = accuracy::testing::k_extremesBox;
using accuracy::testing::k_tauPerVoxel;
const auto sum = accuracy::testing::channelSum;
}  // namespace

TEST(ExtremesRenderCpu, DenserDustInFrontOfAStarDimsItMonotonically) {
    // A slab between the camera and the star: the star's image (summed over its footprint) falls
    // with every increase of τ, in every channel, to 0 at τ = 1e4 per voxel; never NaN.
    MarchSettings s;
    s.multiresLevels = 0;
    const View view = perspectiveView({{0.0, 0.0, 4.0}, glm::dmat3(1.0)}, 20, 15, 15);
    double previous[3] = {1e300, 1e300, 1e300};
    for (double tau : k_tauPerVoxel) {
        auto t = makeScene(k_box, {8, 8, 8}, [&](glm::dvec3 p) { return p.z > 0.5 ? 4.0 * tau : 0.0; }, {{0, 0, -0.5}}, 0.6, 0.6);
        const image::Image withStar = renderCpu(t->scene, view, s);
        MarchSettings noStar = s;
        noStar.drawStars = false;
        const image::Image without = renderCpu(t->scene, view, noStar);
        ASSERT_TRUE(allFinite(withStar.pixels)) << tau;
        for (std::size_t c = 0; c < 3; ++c) {
            const double star = sum(withStar, c) - sum(without, c);
            EXPECT_LE(star, previous[c] * (1 + 1e-6)) << "tau " << tau << " channel " << c;
            EXPECT_GE(star, 0.0);
            previous[c] = star;
        }
    }
    EXPECT_LT(previous[1], 1e-30);
}

TEST(ExtremesRenderCpu, MoreAlbedoBrightensTheScatteredLight) {
    // The same dust lit by the same star: the scattered light grows with the albedo (more of each
    // interaction scatters, and τ_opt = τ_sct/a falls). Checked at thin, unit and thick voxels.
    MarchSettings s;
    s.drawStars = false;
    const View view = perspectiveView({{0.0, 0.0, 4.0}, glm::dmat3(1.0)}, 35, 12, 12);
    for (double tau : {0.01, 1.0, 8.0}) {
        double previous = 0.0;
        for (double a : {0.1, 0.4, 0.7, 1.0}) {
            auto t = makeScene(k_box, {8, 8, 8}, [&](glm::dvec3) { return 4.0 * tau; }, {{0.3, 0.2, 1.5}}, a, 0.6);
            const image::Image img = renderCpu(t->scene, view, s);
            ASSERT_TRUE(allFinite(img.pixels));
            const double v = sum(img, 1);
            EXPECT_GT(v, previous) << "tau " << tau << " albedo " << a;
            previous = v;
        }
    }
}

TEST(ExtremesRenderCpu, MoreMultiresLevelsOnlyBrighten) {
    // Each level adds the positive part of a difference (paper 000 §4.2): pixel by pixel, k + 1
    // levels are at least as bright as k, at every density from empty to 1e4 per voxel.
    for (double tau : {0.0, 1e-3, 1.0, 100.0, 1e4}) {
        auto t = makeScene(k_box, {16, 16, 16}, [&](glm::dvec3 p) { return 8.0 * tau * (1.2 + std::sin(3 * p.x) * std::cos(2 * p.y)); },
                           {{0.1, 0.0, 0.2}}, 0.6, 0.6, 4);
        const View view = perspectiveView({{0.2, 0.1, 3.5}, glm::dmat3(1.0)}, 40, 16, 16);
        image::Image previous;
        for (int levels = 0; levels <= 3; ++levels) {
            MarchSettings s;
            s.drawStars = false;
            s.multiresLevels = levels;
            // The same samples at every level count: with levels the jitter is off
            // (render_scene.h jittersLevel), so the 0-level image is compared at the midpoints too.
            s.jitter = false;
            const image::Image img = renderCpu(t->scene, view, s);
            ASSERT_TRUE(allFinite(img.pixels));
            if (levels > 0) {
                for (std::size_t i = 0; i < img.pixels.size(); ++i)
                    ASSERT_GE(img.pixels[i], previous.pixels[i] * (1 - 1e-6f)) << "tau " << tau << " levels " << levels;
            }
            previous = img;
        }
    }
}

TEST(ExtremesRenderCpu, MoreDustHidesMoreBackground) {
    // A uniform background of 1 seen through dust of increasing depth and no stars: each pixel is
    // the transmittance plus nothing (no light to scatter), so it falls monotonically to 0.
    image::Image bg(16, 8, {"R", "G", "B"});
    for (float& v : bg.pixels) v = 1.0f;
    const View view = perspectiveView({{0.1, 0.1, 4.0}, glm::dmat3(1.0)}, 30, 8, 8);
    std::vector<float> previous(8 * 8 * 3, 2.0f);
    for (double tau : k_tauPerVoxel) {
        auto t = makeScene(k_box, {8, 8, 8}, [&](glm::dvec3) { return 4.0 * tau; }, {}, 0.6, 0.6);
        t->scene.background = &bg;
        MarchSettings s;
        s.minTransmittance = 1e-5;  // the final preset's
        const image::Image img = renderCpu(t->scene, view, s);
        ASSERT_TRUE(allFinite(img.pixels));
        for (std::size_t i = 0; i < img.pixels.size(); ++i) {
            EXPECT_LE(img.pixels[i], previous[i]) << tau;
            EXPECT_LE(img.pixels[i], 1.0f);
        }
        previous = img.pixels;
    }
    for (float v : previous) EXPECT_EQ(v, 0.0f);
}

TEST(ExtremesRenderCpu, UnterminatedRaysThroughOpaqueDustStayFinite) {
    // Regression test (a bug this suite found, since fixed): with minTransmittance = 0 (march the whole ray, a setting
    // MarchSettings accepts) the transmittance underflows to 0 in opaque dust, and the voxel
    // sphere's front correction, transmittance · exp(κ (inside − ds/2)) in
    // core/render/src/cpu_renderer.cpp (marchRayCpu, `front`), becomes 0 · ∞ = NaN once
    // κ (R − ds/2) > 709: here from τ = 1e3 per voxel in the B channel. The result must be the
    // background times 0, i.e. 0.
    image::Image bg(16, 8, {"R", "G", "B"});
    for (float& v : bg.pixels) v = 1.0f;
    const View view = perspectiveView({{0.1, 0.1, 4.0}, glm::dmat3(1.0)}, 30, 4, 4);
    for (double tau : {1e3, 1e4}) {
        auto t = makeScene(k_box, {8, 8, 8}, [&](glm::dvec3) { return 4.0 * tau; }, {}, 0.6, 0.6);
        t->scene.background = &bg;
        MarchSettings s;
        s.minTransmittance = 0.0;
        const image::Image img = renderCpu(t->scene, view, s);
        EXPECT_TRUE(allFinite(img.pixels)) << "tau " << tau;
    }
}

TEST(ExtremesRenderCpu, CameraOnAStarAndGrazingRaysStayFinite) {
    // The camera exactly on a star at a voxel centre and on a voxel corner, looking every cube-face
    // way; rays along the box's edges and through its corners; a star on the box's corner.
    for (double tau : {0.0, 1.0, 1e4}) {
        auto t = makeScene(k_box, {8, 8, 8}, [&](glm::dvec3) { return 4.0 * tau; },
                           {{0.125, 0.125, 0.125}, {0.0, 0.0, 0.0}, {1.0, 1.0, 1.0}}, 0.6, 0.6, 2);
        MarchSettings s;
        s.multiresLevels = 1;
        for (const glm::dvec3 cam : {glm::dvec3{0.125, 0.125, 0.125}, glm::dvec3{0, 0, 0}, glm::dvec3{1, 1, 1}})
            for (image::CubeFace f : image::k_cubeFaces) {
                const image::Image img = renderCpu(t->scene, cubeFaceView({cam, glm::dmat3(1.0)}, glm::dmat3(1.0), f, 8), s);
                ASSERT_TRUE(allFinite(img.pixels)) << tau << " face " << int(f);
            }
        for (const auto& [o, d] : {std::pair{glm::dvec3{-3, -1, -1}, glm::dvec3{1, 0, 0}}, std::pair{glm::dvec3{-1, -1, -3}, glm::dvec3{0, 0, 1}},
                                   std::pair{glm::dvec3{-2, -2, -2}, glm::dvec3{1, 1, 1}}, std::pair{glm::dvec3{1, 1, 3}, glm::dvec3{0, 0, -1}},
                                   std::pair{glm::dvec3{0, 0, 0}, glm::dvec3{1e-300, 0, 1}}}) {
            const RaySample r = marchRayCpu(t->scene, 0, o, d, 1e300, s);
            EXPECT_TRUE(std::isfinite(r.radiance.r) && std::isfinite(r.radiance.g) && std::isfinite(r.radiance.b)) << tau;
            EXPECT_TRUE(r.transmittance.g >= 0.0 && r.transmittance.g <= 1.0) << tau;
        }
    }
}

TEST(ExtremesRenderCpu, ThinDustIsWithinToleranceOfTheReference) {
    // In the thin limit the fast renderer is exact single scattering (docs/rendering.md, within
    // 2% with a fine step) and so is the reference (multiple scattering ~a·τ ≈ 0.5% here): they
    // agree to 4σ of the reference plus 3% (the table's τ interpolation and noise included).
    optics::ScatteringTableParams p;
    p.albedo = 0.6;
    p.phase = std::make_shared<optics::HenyeyGreenstein>(0.6);
    p.grid = {.tauCount = 11, .tauMin = 0.0, .tauMax = 0.05, .muBins = 36};
    p.photons = 200000;
    const optics::ScatteringTable thinTable = optics::computeScatteringTable(p);
    auto t = makeScene(k_box, {10, 10, 10}, [](glm::dvec3 x) { return 0.004 * (1.0 + 0.5 * std::cos(2 * x.x)); }, {{0.2, 0.1, 0.0}}, 0.6, 0.6);
    t->scene.optics.table = &thinTable;
    MarchSettings s;
    s.stepVoxels = 0.1;
    const glm::dvec3 cam{0.0, 0.0, 3.0};
    for (const glm::dvec3 target : {glm::dvec3{0.6, 0.1, 0.0}, glm::dvec3{-0.3, -0.4, 0.2}}) {
        const glm::dvec3 d = glm::normalize(target - cam);
        const RaySample fast = marchRayCpu(t->scene, 0, cam, d, 1e300, s);
        const accuracy::ReferenceRay ref = accuracy::traceReferenceRay(t->scene, *p.phase, cam, d, 20000, 4);
        EXPECT_NEAR(fast.radiance.g, ref.mean.g, 4 * ref.standardError.g + 0.03 * ref.mean.g);
        EXPECT_NEAR(fast.radiance.b, ref.mean.b, 4 * ref.standardError.b + 0.03 * ref.mean.b);
        EXPECT_LT(ref.standardError.g, 0.02 * ref.mean.g);
    }
}

TEST(AutoQuality, ThinDustSkipsMultiresWithBoundedErrorDenseKeepsIt) {
    // The saving: thin, clumpy dust gets no multires levels, a third fewer rays than three levels
    // cast. The bounded error: against the exact reference, the automatic choice is at least as
    // close as three levels are (in thin dust the levels add only rectified resampling
    // differences, ~10% here) and within 5% plus the reference's noise. Dense dust keeps them.
    auto thin = makeScene(k_box, {16, 16, 16}, [](glm::dvec3 p) { return 0.02 * (1.1 + std::sin(4 * p.x)); }, {{0.1, 0.0, 0.2}}, 0.6, 0.6, 4);
    optics::ScatteringTableParams p;
    p.albedo = 0.6;
    p.phase = std::make_shared<optics::HenyeyGreenstein>(0.6);
    p.grid = {.tauCount = 21, .tauMin = 0.0, .tauMax = 0.2, .muBins = 36};
    p.photons = 50000;
    const optics::ScatteringTable thinTable = optics::computeScatteringTable(p);
    thin->scene.optics.table = &thinTable;
    MarchSettings final3;
    final3.stepVoxels = 0.25;
    final3.multiresLevels = 3;
    final3.drawStars = false;
    // The multires choice alone: the same (midpoint) samples with and without levels, since with
    // levels the jitter is off (render_scene.h jittersLevel); the jitter's own error is the gate's
    // and TheJitterIsFixedPerPixelAndTurnsTheStepsStructureIntoNoise's.
    final3.jitter = false;
    const glm::dvec3 camera{0.2, 0.1, 3.5};
    const MarchSettings autoThin = autoMarchSettings(final3, thin->scene, camera);
    EXPECT_EQ(autoThin.multiresLevels, 0);
    EXPECT_LT(double(multiresRayCount(16, 16, 0)), 0.76 * double(multiresRayCount(16, 16, 3)));
    const View view = perspectiveView({{0.2, 0.1, 3.5}, glm::dmat3(1.0)}, 40, 16, 16);
    const accuracy::ReferenceImage ref = accuracy::renderReference(thin->scene, *p.phase, view, {.samplesPerPixel = 64, .seed = 2});
    auto relRms = [&](const image::Image& img, const image::Image& truth) {
        double num = 0, den = 0;
        for (std::size_t i = 0; i < img.pixels.size(); ++i) {
            num += double(img.pixels[i] - truth.pixels[i]) * double(img.pixels[i] - truth.pixels[i]);
            den += double(truth.pixels[i]) * double(truth.pixels[i]);
        }
        return std::sqrt(num / den);
    };
    image::Image zero = ref.radiance;
    for (float& v : zero.pixels) v = 0.0f;
    const double noise = relRms(ref.standardError, zero);
    const double errAuto = relRms(renderCpu(thin->scene, view, autoThin), ref.radiance);
    const double err3 = relRms(renderCpu(thin->scene, view, final3), ref.radiance);
    RecordProperty("auto error", std::to_string(errAuto));
    RecordProperty("3 levels error", std::to_string(err3));
    EXPECT_LE(errAuto, err3);
    EXPECT_LT(errAuto, 0.05 + 4 * noise);
    auto dense = makeScene(k_box, {16, 16, 16}, [](glm::dvec3) { return 8.0; }, {{0.1, 0.0, 0.2}}, 0.6, 0.6, 4);
    EXPECT_EQ(autoMarchSettings(final3, dense->scene, camera).multiresLevels, 3);
    // A camera next to the star keeps only the levels whose voxels are small beside its distance
    // (16 voxels over 2 pc: edges 0.25, 0.5, 1 pc at levels 1-3; the camera 0.6 pc away).
    EXPECT_EQ(autoMarchSettings(final3, dense->scene, {0.1, 0.0, 0.8}).multiresLevels, 2);
    EXPECT_EQ(autoMarchSettings(final3, dense->scene, {0.1, 0.0, 0.2}).multiresLevels, 0);
    // Never raised beyond the preset, never beyond the pyramid.
    MarchSettings one = final3;
    one.multiresLevels = 1;
    EXPECT_EQ(autoMarchSettings(one, dense->scene, camera).multiresLevels, 1);
    auto shallow = makeScene(k_box, {16, 16, 16}, [](glm::dvec3) { return 8.0; }, {}, 0.6, 0.6, 2);
    EXPECT_EQ(recommendedMultiresLevels(shallow->scene, camera, 3), 1);
}
