// The CPU reference renderer against exact single scattering, and the paper's qualitative
// results (paper 000 section 4.1, Fig. 5, Figs. 7 and 9).
#include "dustdome/optics/phase_function.h"
#include "dustdome/render/cpu_renderer.h"

#include "test_scenes.h"

#include <gtest/gtest.h>

#include <glm/geometric.hpp>

#include <cmath>
#include <cstdio>
#include <numbers>

using namespace dustdome;
using namespace dustdome::render;
using namespace dustdome::render::testing;

namespace {
constexpr double k_pi = std::numbers::pi;
const volumes::Box k_box{{-1, -1, -1}, {2, 2, 2}};
const glm::dvec3 k_forward{0, 0, -1};

double luminance(const optics::Rgb& c) { return c.r + c.g + c.b; }

// A slab of V-band depth `sigma` per pc between z0 and z1, zero elsewhere.
std::function<double(glm::dvec3)> slab(double z0, double z1, double sigma) {
    return [=](glm::dvec3 p) { return p.z > z0 && p.z < z1 ? sigma : 0.0; };
}
}  // namespace

TEST(CpuRenderer, ThinDustConvergesToExactSingleScattering) {
    // DESIGN.md: with the table's normalization the renderer converges to exact single
    // scattering for thin dust. Uniform dust of 0.02 τ_sct/pc fills the box; a star at the centre;
    // the ray passes it at 0.5 pc, so μ sweeps from -0.89 to +0.89. The table runs to τ = 0.1 so
    // that linear interpolation between its rows is exact to 0.1%.
    const double sigma = 0.02, a = 0.6, g = 0.6;
    auto t = makeScene(k_box, {32, 32, 32}, [=](glm::dvec3) { return sigma; }, {{{0, 0, 0}}}, a, g, 1,
                       0.1, 400000);
    const glm::dvec3 camera(0, 0.5, 3);
    MarchSettings settings;
    settings.stepVoxels = 0.25;
    const RaySample got = marchRayCpu(t->scene, 0, camera, k_forward, 1e30, settings);

    // The reference: ∫ σ_c p(μ)/(2π) Φ/(4π r²) e^{-k_c σ (s_cam + r)/a} ds by the midpoint rule
    // with 20000 steps from z = 1 to z = -1 (the camera's path in the box starts at z = 1).
    const optics::HenyeyGreenstein hg(g);
    const optics::Rgb k = t->scene.optics.extinctionRatio;
    double ref[3] = {0, 0, 0};
    const int n = 20000;
    for (int i = 0; i < n; ++i) {
        const double z = 1.0 - (i + 0.5) * 2.0 / n, ds = 2.0 / n;
        const glm::dvec3 x(0, 0.5, z);
        const double r = glm::length(x);
        const double mu = glm::dot(x / r, -k_forward);
        const double kc[3] = {k.r, k.g, k.b};
        for (int c = 0; c < 3; ++c) {
            const double ext = std::exp(-kc[c] * sigma * ((1.0 - z) + r) / a);
            ref[c] += kc[c] * sigma * hg.pdf(mu) / (2 * k_pi) / (4 * k_pi * r * r) * ext * ds;
        }
    }
    // 2%: the table's thin limit holds to 1% (optics tests), its Monte-Carlo noise averaged over
    // the ~60 μ bins the ray crosses is ~0.5% at 400000 photons per row, the star-depth sweep and
    // the 1/r² rule for the star's own voxel add < 0.5% here.
    EXPECT_NEAR(got.radiance.r / ref[0], 1.0, 0.02);
    EXPECT_NEAR(got.radiance.g / ref[1], 1.0, 0.02);
    EXPECT_NEAR(got.radiance.b / ref[2], 1.0, 0.02);
    const double tau = 2.0 * sigma / a;  // optical depth of the ray's path through the box
    // The grid stores σ as float: relative rounding 2^-24 in τ.
    EXPECT_NEAR(got.transmittance.g, std::exp(-tau), 1e-7);
}

TEST(CpuRenderer, ForwardPeakedPhaseFunctionsMatchExactSingleScatteringInAThinSphere) {
    // Issue 21 item 4. A uniform sphere of radius 0.9 pc, radial τ_sct = 0.01 (thin: the voxel's
    // multiple scattering and the sphere's are below 1%), 64³ voxels over [−1, 1]³, a star at the
    // centre, seen from outside at p/R = 0.1, 0.3, 0.6. At p/R = 0.1 the ray's scattering angle
    // never falls below 5.7°, so the renderer must resolve the phase function's forward peak
    // there without smearing the light inside 5.7° over it.
    // Tolerances (issue 21): 5% up to g = 0.95, 20% above. The geometry's own error (the sphere's
    // edge voxelized, the thin table's MC noise at 400000 photons per row over the tens of μ bins
    // the ray crosses) is the g = 0.6 case's (about 1%).
    const double R = 0.9, sigma = 0.01 / R, a = 0.6;
    const volumes::Box box{{-1, -1, -1}, {2, 2, 2}};
    for (const double g : {0.6, 0.9, 0.95, 0.99, 0.999}) {
        auto t = makeScene(box, {64, 64, 64}, [=](glm::dvec3 x) { return glm::length(x) < R ? sigma : 0.0; },
                           {{{0, 0, 0}}}, a, g, 1, 0.1, 400000);
        MarchSettings settings;
        settings.stepVoxels = 0.25;
        settings.exactSource = true;
        for (const double pr : {0.1, 0.3, 0.6}) {
            const double b = pr * R;
            const RaySample got = marchRayCpu(t->scene, 0, {0, b, 3}, k_forward, 1e30, settings);
            const auto ref = thinSphereSingleScattering(R, sigma, b, a, g, t->scene.optics.extinctionRatio);
            const double tolerance = g <= 0.95 ? 0.05 : 0.20;
            const double ratio[3] = {got.radiance.r / ref[0], got.radiance.g / ref[1], got.radiance.b / ref[2]};
            std::printf("g = %.3f  p/R = %.1f  renderer/exact (R, V, B) = %.4f %.4f %.4f\n", g, pr, ratio[0],
                        ratio[1], ratio[2]);
            for (int c = 0; c < 3; ++c)
                EXPECT_NEAR(ratio[c], 1.0, tolerance) << "g " << g << " p/R " << pr << " channel " << c;
        }
    }
}

TEST(CpuRenderer, ForwardPeaksAreResolvedWithinATenthOfTheSpheresRadius) {
    // Issue 21 item 4, nearer the star than its p/R ≥ 0.1 (docs/optics.md "The forward peak"):
    // at p/R = 0.02-0.073 a line of sight sees scattering angles down to p/R rad, inside the
    // default grid's 4° clamp, where the forward bin's mean made g = 0.95 25% too bright (p/R =
    // 0.05) and g = 0.999 46× (exact bin averages). optics::forwardPeakGrid narrows the clamp to the
    // peak's core; its own binning error is ≤ 0.6% here. The sphere of the test above; the rays
    // pass the star at 0.58-2.1 voxels (the nearest just inside its voxel sphere, R_v = 0.62). 3%: the binning's 0.6%, the 1% of the
    // scene's own (the g = 0.6 row above), the table's Monte-Carlo noise in the few forward bins
    // that hold this light (400000 photons per row, half of them in the peak's bins at g ≥ 0.95),
    // and the sub-samples' quadrature in θ near the star.
    const double R = 0.9, sigma = 0.01 / R, a = 0.6;
    const volumes::Box box{{-1, -1, -1}, {2, 2, 2}};
    for (const double g : {0.9, 0.95, 0.99, 0.999}) {
        auto t = makeScene(box, {64, 64, 64}, [=](glm::dvec3 x) { return glm::length(x) < R ? sigma : 0.0; },
                           {{{0, 0, 0}}}, a, g, 1, 0.1, 400000);
        MarchSettings settings;
        settings.stepVoxels = 0.25;
        settings.exactSource = true;
        for (const double pr : {0.02, 0.033, 0.05, 0.073}) {
            const double b = pr * R;
            // Off the voxel grid's planes, as the star's-voxel test below.
            const RaySample got = marchRayCpu(t->scene, 0, {0.3 * b, std::sqrt(0.91) * b, 3}, k_forward, 1e30, settings);
            const auto ref = thinSphereSingleScattering(R, sigma, b, a, g, t->scene.optics.extinctionRatio);
            const double ratio[3] = {got.radiance.r / ref[0], got.radiance.g / ref[1], got.radiance.b / ref[2]};
            std::printf("g = %.3f  p/R = %.3f  renderer/exact (R, V, B) = %.4f %.4f %.4f\n", g, pr, ratio[0],
                        ratio[1], ratio[2]);
            for (int c = 0; c < 3; ++c)
                EXPECT_NEAR(ratio[c], 1.0, 0.03) << "g " << g << " p/R " << pr << " channel " << c;
        }
    }
}

TEST(CpuRenderer, ARayThroughTheStarsOwnVoxelIsExactSingleScattering) {
    // Issue 21 (docs/accuracy.md "The camera inside"): rays that pass the star inside its voxel
    // sphere (radius R_v = 0.62 voxel) and just outside it, at impact parameter b, in the thin
    // sphere of the test above (g = 0.6), against exact single scattering at that b. Their light
    // peaks as the line integral of 1/r², about π/b: the voxel sphere's mean 3/R_v² gave a plateau
    // of 6√(R_v² − b²)/R_v² instead (0.19 of the exact value at b = 0.1 R_v), which the march's
    // per-step integral of 1/r² and μ (march_shared.glsl starStepSubsamples) replaces. At the draft
    // step (1 voxel, the coarsest sampling of μ) and the final one (a quarter voxel). 2%: as
    // ThinDustConvergesToExactSingleScattering (the table's thin limit 1%, its Monte-Carlo noise
    // over the μ bins the ray sweeps 0.5%) plus the sub-samples' quadrature in θ (below 0.5%).
    const double R = 0.9, sigma = 0.01 / R, a = 0.6, g = 0.6;
    const volumes::Box box{{-1, -1, -1}, {2, 2, 2}};
    auto t = makeScene(box, {64, 64, 64}, [=](glm::dvec3 x) { return glm::length(x) < R ? sigma : 0.0; },
                       {{{0, 0, 0}}}, a, g, 1, 0.1, 400000);
    const double voxelSphere = optics::k_voxelSphereRadius * t->scene.dust->level(0).voxelLength();
    for (const double stepVoxels : {1.0, 0.25}) {
        MarchSettings settings;
        settings.stepVoxels = stepVoxels;
        settings.exactSource = true;
        for (const double f : {0.01, 0.1, 0.3, 0.6, 0.9, 1.5, 4.0}) {
            const double b = f * voxelSphere;
            // Off the voxel grid's planes (x = 0.3 b): any direction of approach to the star.
            const RaySample got = marchRayCpu(t->scene, 0, {0.3 * b, std::sqrt(0.91) * b, 3}, k_forward, 1e30, settings);
            const auto ref = thinSphereSingleScattering(R, sigma, b, a, g, t->scene.optics.extinctionRatio);
            const double ratio[3] = {got.radiance.r / ref[0], got.radiance.g / ref[1], got.radiance.b / ref[2]};
            std::printf("step %.2f  b/R_v = %.2f  renderer/exact (R, V, B) = %.4f %.4f %.4f\n", stepVoxels, f,
                        ratio[0], ratio[1], ratio[2]);
            for (int c = 0; c < 3; ++c)
                EXPECT_NEAR(ratio[c], 1.0, 0.02) << "step " << stepVoxels << " b/R_v " << f << " channel " << c;
        }
        // A ray through the star itself: b is floored (k_starMinImpact), the light finite and
        // brighter than at any b above.
        const RaySample through = marchRayCpu(t->scene, 0, {0, 0, 3}, k_forward, 1e30, settings);
        const RaySample nearest =
            marchRayCpu(t->scene, 0, {0.003 * voxelSphere, 0.0095 * voxelSphere, 3}, k_forward, 1e30, settings);
        for (const double v : {through.radiance.r, through.radiance.g, through.radiance.b}) EXPECT_TRUE(std::isfinite(v));
        EXPECT_GT(through.radiance.g, nearest.radiance.g);
    }
}

TEST(CpuRenderer, ThinDustInFrontOfTheStarIsMuchBrighterThanBehindIt) {
    // Paper 000 section 4.1: forward scattering. The same thin layer, once between the star and
    // the camera, once behind the star. HG g = 0.6: p(1)/p(-1) = ((1+g)/(1-g))³ = 64; over the
    // layer's spread of angles the ratio stays far above 5.
    const glm::dvec3 camera(0, 0, 8);
    MarchSettings s;
    auto front = makeScene(k_box, {32, 32, 32}, slab(0.5, 0.75, 0.05), {{{0, 0, 0}}}, 0.6, 0.6);
    auto back = makeScene(k_box, {32, 32, 32}, slab(-0.75, -0.5, 0.05), {{{0, 0, 0}}}, 0.6, 0.6);
    const glm::dvec3 dir = glm::normalize(glm::dvec3(0.1, 0.05, -8));
    const RaySample f = marchRayCpu(front->scene, 0, camera, dir, 1e30, s);
    const RaySample b = marchRayCpu(back->scene, 0, camera, dir, 1e30, s);
    EXPECT_GT(luminance(f.radiance), 5.0 * luminance(b.radiance));
}

TEST(CpuRenderer, ThinVeilsAreBluerThanTheStarDenseDustBehindTakesItsColour) {
    // Paper 000 Fig. 5, for a white star: thin dust in front and behind scatters blue more
    // (τ_B/τ_R = k_B/k_R ≈ 1.77 at R_V = 3.1); dense dust behind the star reflects the star's
    // colour (every channel saturates), and dense dust in front reddens and dims the star.
    const glm::dvec3 camera(0, 0, 8);
    const glm::dvec3 dir = glm::normalize(glm::dvec3(0.12, 0.0, -8));
    MarchSettings s;
    auto thinFront = makeScene(k_box, {32, 32, 32}, slab(0.5, 0.75, 0.05), {{{0, 0, 0}}}, 0.6, 0.6);
    auto thinBack = makeScene(k_box, {32, 32, 32}, slab(-0.75, -0.5, 0.05), {{{0, 0, 0}}}, 0.6, 0.6);
    auto denseBack = makeScene(k_box, {32, 32, 32}, slab(-1, -0.5, 300.0), {{{0, 0, 0}}}, 0.6, 0.6);
    for (const TestScene* t : {thinFront.get(), thinBack.get()}) {
        const RaySample r = marchRayCpu(t->scene, 0, camera, dir, 1e30, s);
        EXPECT_GT(r.radiance.b / r.radiance.r, 1.5) << "a thin veil is bluer than its star";
    }
    const RaySample dense = marchRayCpu(denseBack->scene, 0, camera, dir, 1e30, s);
    const double ratio = dense.radiance.b / dense.radiance.r;
    EXPECT_GT(ratio, 0.8);
    EXPECT_LT(ratio, 1.25) << "dense dust behind the star reflects the star's colour";

    auto denseFront = makeScene(k_box, {32, 32, 32}, slab(0.25, 0.75, 4.0), {{{0, 0, 0}}}, 0.6, 0.6);
    const glm::dvec3 toStar = -camera;
    const RaySample through = marchRayCpu(denseFront->scene, 0, camera, toStar, glm::length(toStar), s);
    // Transmitted starlight: T_c = exp(-k_c · 4 · 0.5 / 0.6) per channel: dimmer, and redder.
    EXPECT_NEAR(through.transmittance.g, std::exp(-4.0 * 0.5 / 0.6), 0.02 * through.transmittance.g);
    EXPECT_LT(through.transmittance.b, through.transmittance.g);
    EXPECT_LT(through.transmittance.g, through.transmittance.r);
}

TEST(CpuRenderer, EachMultiresLevelOnlyBrightensAndMostInFront) {
    // Paper 000 Figs. 7 and 9: a homogeneous layer in front of the star gains visibly from
    // wide-range multiple scattering, the same layer behind it little. The layers sit two
    // coarsest-level voxels (1 pc at level 3) away from the star, so that averaging never moves
    // dust into the star's own voxel: the method assumes smooth dust (paper 000 section 4.2).
    const int size = 24;
    const RenderCamera camera{{0, 0, 12}, glm::dmat3(1.0)};
    const View view = perspectiveView(camera, 30, size, size);
    const volumes::Box box{{-4, -4, -4}, {8, 8, 8}};
    auto front = makeScene(box, {64, 64, 64}, slab(2.0, 3.0, 0.2), {{{0, 0, 0}}}, 0.6, 0.6, 4);
    auto back = makeScene(box, {64, 64, 64}, slab(-3.0, -2.0, 0.2), {{{0, 0, 0}}}, 0.6, 0.6, 4);
    MarchSettings s;
    s.drawStars = false;
    double gain[2] = {0, 0}, base[2] = {0, 0};
    int which = 0;
    for (const TestScene* t : {front.get(), back.get()}) {
        double previous = 0, first = 0;
        image::Image last;
        for (int levels = 0; levels <= 3; ++levels) {
            s.multiresLevels = levels;
            const image::Image img = renderCpu(t->scene, view, s);
            double total = 0;
            for (std::size_t i = 0; i < img.pixels.size(); ++i) {
                ASSERT_TRUE(std::isfinite(img.pixels[i]));
                if (levels > 0) {
                    ASSERT_GE(img.pixels[i], last.pixels[i]) << "levels " << levels << " pixel " << i;
                }
                total += double(img.pixels[i]);
            }
            if (levels == 0) first = total;
            EXPECT_GE(total, previous);
            previous = total;
            last = img;
        }
        base[which] = first;
        gain[which++] = previous / first - 1.0;
    }
    // Measured with this geometry: +36% in front, +24% behind (relative), and in absolute terms
    // the front layer (forward scattering, much brighter at level 0) gains far more.
    EXPECT_GT(gain[0], 0.05) << "a visible brightening in front of the star";
    EXPECT_GT(gain[0], gain[1]) << "front gains more than back, relative to its level-0 image";
    EXPECT_GT(gain[0] * base[0], 5.0 * gain[1] * base[1]) << "and far more in absolute terms";
}

TEST(CpuRenderer, StarsAreDrawnWithTheirFluxAndDimmedByDust) {
    // An empty volume: the star's image carries exactly its flux Φ/(4π d²) (integrated over the
    // footprint's solid angle); with dust in front, times the transmittance.
    const RenderCamera camera{{0, 0, 5}, glm::dmat3(1.0)};
    const View view = perspectiveView(camera, 20, 64, 64);
    MarchSettings s;
    auto empty = makeScene(k_box, {8, 8, 8}, [](glm::dvec3) { return 0.0; }, {{{0.01, 0.02, 0}, {2, 1, 0.5}}}, 0.6, 0.6);
    const image::Image img = renderCpu(empty->scene, view, s);
    double flux[3] = {0, 0, 0};
    for (int y = 0; y < 64; ++y)
        for (int x = 0; x < 64; ++x)
            for (int c = 0; c < 3; ++c) flux[c] += double(img.at(x, y, std::size_t(c))) * view.pixelSolidAngle(x, y);
    const double d2 = 0.01 * 0.01 + 0.02 * 0.02 + 25.0;
    // The footprint is normalized by its sum over its pixels weighted by their solid angles
    // (render/star_image.h): exact but for the float image's rounding.
    EXPECT_NEAR(flux[0], 2.0 / (4 * k_pi * d2), 1e-5 * flux[0]);
    EXPECT_NEAR(flux[1], 1.0 / (4 * k_pi * d2), 1e-5 * flux[1]);
    EXPECT_NEAR(flux[2], 0.5 / (4 * k_pi * d2), 1e-5 * flux[2]);
}

TEST(CpuRenderer, ExtremesStayFinite) {
    // Issue 6 item 10: per-voxel τ from 0 to 1e4, albedo 0 and 1, g near ±1, a star inside a dense
    // voxel, rays grazing the box, degenerate volumes. No NaN or Inf reaches an image.
    MarchSettings s;
    s.multiresLevels = 1;
    const RenderCamera outside{{0.3, 0.2, 4}, glm::dmat3(1.0)};
    const RenderCamera inside{{0.1, 0.1, 0.1}, glm::dmat3(1.0)};
    struct Case {
        double sigmaPerPc, albedo, g;
    };
    for (const Case c : {Case{0.0, 0.6, 0.6}, Case{8e4, 0.6, 0.6}, Case{8.0, 0.0, 0.6}, Case{8.0, 1.0, 0.6},
                         Case{8.0, 0.6, 0.999}, Case{8.0, 0.6, -0.999}}) {
        // 8 voxels over 2 pc: per-voxel τ = σ / 4; 8e4 gives 2e4.
        auto t = makeScene(k_box, {8, 8, 8}, [&](glm::dvec3) { return c.sigmaPerPc; },
                           {{{0.0, 0.0, 0.0}}, {{0.125, 0.125, 0.125}}}, c.albedo, c.g, 2, 10.0, 2000);
        for (const RenderCamera& cam : {outside, inside}) {
            const image::Image img = renderCpu(t->scene, perspectiveView(cam, 60, 16, 16), s);
            for (float v : img.pixels) ASSERT_TRUE(std::isfinite(v)) << c.sigmaPerPc << " " << c.albedo << " " << c.g;
        }
    }
    // One voxel thick, and a ray grazing the box's face exactly.
    auto thin = makeScene({{-1, -1, 0}, {2, 2, 0.01}}, {8, 8, 1}, [](glm::dvec3) { return 50.0; }, {{{0, 0, 0.5}}}, 0.6, 0.6, 2);
    const RaySample graze = marchRayCpu(thin->scene, 0, {-3, 0, 0.01}, {1, 0, 0}, 1e30, s);
    EXPECT_TRUE(std::isfinite(graze.radiance.g));
    const image::Image img = renderCpu(thin->scene, perspectiveView({{0, 0, 3}, glm::dmat3(1.0)}, 90, 16, 16), s);
    for (float v : img.pixels) ASSERT_TRUE(std::isfinite(v));
}

TEST(CpuRenderer, BackgroundIsSeenThroughTheDustAndReddened) {
    // An equirectangular background, smooth in longitude and latitude. Through empty space the
    // image is the background itself; through a slab of V-band depth 0.5/pc · 0.5 pc per channel
    // c it is dimmed by exp(-k_c · 0.25 / a), more in blue than in red (paper 000 Fig. 8).
    image::Image bg(64, 32, {"R", "G", "B"});
    for (int y = 0; y < 32; ++y)
        for (int x = 0; x < 64; ++x)
            for (std::size_t c = 0; c < 3; ++c)
                bg.at(x, y, c) = float(1.0 + 0.5 * std::sin(2 * k_pi * (x + 0.5) / 64) + 0.1 * double(c) + 0.01 * y);
    const View view = perspectiveView({{0.1, 0.2, 4}, glm::dmat3(1.0)}, 20, 16, 16);
    MarchSettings s;
    s.drawStars = false;
    auto empty = makeScene(k_box, {8, 8, 8}, [](glm::dvec3) { return 0.0; }, {}, 0.6, 0.6);
    empty->scene.background = &bg;
    const image::Image clear = renderCpu(empty->scene, view, s);
    for (int y = 0; y < 16; ++y)
        for (int x = 0; x < 16; ++x) {
            const optics::Rgb b = sampleBackground(bg, view.direction(2.0 * (x + 0.5) / 16 - 1, 2.0 * (y + 0.5) / 16 - 1));
            ASSERT_NEAR(clear.at(x, y, 0), b.r, 1e-6);
            ASSERT_NEAR(clear.at(x, y, 2), b.b, 1e-6);
        }
    auto dusty = makeScene(k_box, {8, 8, 8}, slab(0.0, 0.5, 0.5), {}, 0.6, 0.6);
    dusty->scene.background = &bg;
    const image::Image through = renderCpu(dusty->scene, view, s);
    const optics::Rgb k = dusty->scene.optics.extinctionRatio;
    // The slab's faces sit on voxel boundaries (z = 0 and 0.5 with 0.25 pc voxels), where the
    // trilinear sample is the exact mean: the depth along the near-axial rays is 0.25 to 0.1%.
    for (int y = 4; y < 12; ++y)
        for (int x = 4; x < 12; ++x) {
            EXPECT_NEAR(through.at(x, y, 0) / clear.at(x, y, 0), std::exp(-k.r * 0.25 / 0.6), 0.01);
            EXPECT_NEAR(through.at(x, y, 2) / clear.at(x, y, 2), std::exp(-k.b * 0.25 / 0.6), 0.01);
        }
    // Wrapping in longitude: the seam behind the camera (u = 0 and 1) is continuous.
    const optics::Rgb left = sampleBackground(bg, {-1e-9, 0, 1}), right = sampleBackground(bg, {1e-9, 0, 1});
    EXPECT_NEAR(left.g, right.g, 1e-6);
}
