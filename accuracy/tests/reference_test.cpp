// The exact reference against the published slab values (shared/DESIGN.md "Reference values for
// tests"), energy conservation, determinism, and the single-scattering limit in 3D. CI runs the
// reduced photon counts below; `dustdome accuracy report` runs the full counts (docs/accuracy.md).
// Tolerances: 4 standard errors of the Monte-Carlo estimate (a false alarm once in ~16000 runs per
// assertion), the reference values being exact to their printed digits.
#include "dustdome/accuracy/path_tracer.h"
#include "dustdome/accuracy/report.h"
#include "dustdome/accuracy/slab.h"
#include "dustdome/color/config.h"
#include "dustdome/fisheye/resample.h"
#include "dustdome/optics/extinction.h"
#include "dustdome/testing/error_of.h"
#include "dustdome/volumes/illumination.h"

#include <gtest/gtest.h>

#include <tbb/global_control.h>
#include <tbb/task_arena.h>

#include <cmath>
#include <memory>
#include <numbers>
#include <vector>

using namespace dustdome;
using namespace dustdome::accuracy;

namespace {

constexpr std::uint64_t k_ciPhotons = 1u << 18;

void expectWithin4Sigma(double value, double error, double expected, const char* what) {
    EXPECT_GT(error, 0.0) << what;
    EXPECT_NEAR(value, expected, 4.0 * error) << what << " (standard error " << error << ")";
}

struct SlabCase {
    double g, albedo, tau, mu0, R, T;  // T < 0: not given
};

}  // namespace

TEST(ReferenceSlab, MatchesVanDeHulstAndDisort) {
    // DESIGN.md's table: HG g = 0.75 conservative slabs at normal incidence, isotropic thick slabs
    // at grazing incidence (μ0 = 0.1).
    for (const SlabCase& c : {SlabCase{0.75, 1.0, 1.0, 1.0, 0.078742, 0.553379},
                              SlabCase{0.75, 1.0, 8.0, 1.0, 0.506418, 0.493247},
                              SlabCase{0.0, 0.2, 32.0, 0.1, 0.082661, -1.0},
                              SlabCase{0.0, 1.0, 32.0, 0.1, 0.978453, 0.021548}}) {
        const optics::HenyeyGreenstein phase(c.g);
        const SlabResult r = simulateSlab({.opticalDepth = c.tau, .albedo = c.albedo, .phase = &phase, .mu0 = c.mu0},
                                          2 * k_ciPhotons, 11);
        SCOPED_TRACE("g=" + std::to_string(c.g) + " a=" + std::to_string(c.albedo) + " tau=" + std::to_string(c.tau));
        expectWithin4Sigma(r.reflected, r.reflectedError, c.R, "R");
        // The test has power: at this reduced count 4σ stays below 2% of R (R ≥ 0.078); the full
        // count of the report brings it below 0.5%.
        EXPECT_LT(4.0 * r.reflectedError, 0.02 * c.R);
        if (c.T >= 0.0) expectWithin4Sigma(r.transmittedDiffuse, r.transmittedDiffuseError, c.T, "T");
    }
}

TEST(ReferenceSlab, SemiInfinitePlaneAlbedo) {
    // r = 1 − H(1)√(1 − a) (Chandrasekhar), DESIGN.md: a = 0.6 → 0.15541, a = 0.9 → 0.41495. A slab
    // of τ = 200 is semi-infinite for these albedos (transmission ~exp(−√(3(1−a)) τ) < 1e-40).
    const optics::HenyeyGreenstein iso(0.0);
    for (auto [a, expected] : {std::pair{0.6, 0.15541}, std::pair{0.9, 0.41495}}) {
        const SlabResult r = simulateSlab({.opticalDepth = 200.0, .albedo = a, .phase = &iso, .mu0 = 1.0}, k_ciPhotons, 5);
        expectWithin4Sigma(r.reflected, r.reflectedError, expected, a == 0.6 ? "a=0.6" : "a=0.9");
        EXPECT_EQ(r.transmittedDiffuse, 0.0);
    }
}

TEST(ReferenceSlab, ConservesEnergyAtAlbedoOne) {
    // With a = 1 nothing is absorbed: reflected + diffuse + direct transmission = the incident flux,
    // photon by photon (weights stay 1, roulette never acts), so to rounding. The direct part is
    // binomial with p = exp(−τ/μ0).
    const optics::HenyeyGreenstein hg(0.75), back(-0.9);
    for (const optics::PhaseFunction* phase : {static_cast<const optics::PhaseFunction*>(&hg), static_cast<const optics::PhaseFunction*>(&back)})
        for (double tau : {0.01, 1.0, 8.0})
            for (double mu0 : {1.0, 0.3}) {
                const SlabResult r = simulateSlab({.opticalDepth = tau, .albedo = 1.0, .phase = phase, .mu0 = mu0}, 1u << 15, 3);
                EXPECT_NEAR(r.reflected + r.transmittedDiffuse + r.transmittedDirect, 1.0, 1e-12);
                EXPECT_NEAR(r.absorbed, 0.0, 1e-12);
                const double p = std::exp(-tau / mu0);
                EXPECT_NEAR(r.transmittedDirect, p, 4.0 * std::sqrt(p * (1 - p) / double(r.photons)) + 1e-12);
            }
    // DESIGN.md's conservative rows add up too: R + T + exp(−τ) = 1 to their printed digits.
    EXPECT_NEAR(0.078742 + 0.553379 + std::exp(-1.0), 1.0, 2e-6);
    EXPECT_NEAR(0.506418 + 0.493247 + std::exp(-8.0), 1.0, 2e-6);
    // And absorption removes light: at a = 0.5 a tenth of a thick slab's light is not all returned.
    const SlabResult half = simulateSlab({.opticalDepth = 8.0, .albedo = 0.5, .phase = &hg, .mu0 = 1.0}, 1u << 15, 3);
    EXPECT_GT(half.absorbed, 0.5);
}

TEST(ReferenceSlab, NullCollisionsChangeNothingButTheNoise) {
    // Delta tracking against majorants 1x and 4x the extinction: the same expectation.
    const optics::HenyeyGreenstein hg(0.75);
    const SlabResult a = simulateSlab({.opticalDepth = 1.0, .albedo = 1.0, .phase = &hg, .majorantFactor = 1.0}, k_ciPhotons, 1);
    const SlabResult b = simulateSlab({.opticalDepth = 1.0, .albedo = 1.0, .phase = &hg, .majorantFactor = 4.0}, k_ciPhotons, 2);
    EXPECT_NEAR(a.reflected, b.reflected, 4.0 * std::hypot(a.reflectedError, b.reflectedError));
    EXPECT_NEAR(a.transmittedDiffuse, b.transmittedDiffuse, 4.0 * std::hypot(a.transmittedDiffuseError, b.transmittedDiffuseError));
}

TEST(ReferenceSlab, BadProblemsAreNamed) {
    const optics::HenyeyGreenstein hg(0.5);
    EXPECT_EQ(dustdome::testing::errorOf([&] { simulateSlab({.opticalDepth = -1, .phase = &hg}, 10); }),
              "slab: opticalDepth must be finite and > 0 (got -1)");
    EXPECT_EQ(dustdome::testing::errorOf([&] { simulateSlab({.albedo = 1.5, .phase = &hg}, 10); }),
              "slab: albedo must be in [0, 1] (got 1.5)");
    EXPECT_EQ(dustdome::testing::errorOf([&] { simulateSlab({}, 10); }), "slab: no phase function");
}

namespace {

// A small 3D scene owned by the test: thin smooth dust in a 2 pc box and one star.
struct OwnedScene {
    std::unique_ptr<volumes::DustPyramid> pyramid;
    std::unique_ptr<volumes::StarIllumination> illumination;
    render::RenderScene scene;
};

std::unique_ptr<OwnedScene> thinScene(double sigmaPerPc, double albedo) {
    const volumes::MemoryBudget budget = volumes::MemoryBudget::system();
    volumes::DustGrid grid({12, 12, 12}, {{-1, -1, -1}, {2, 2, 2}}, budget, "test dust");
    for (int k = 0; k < 12; ++k)
        for (int j = 0; j < 12; ++j)
            for (int i = 0; i < 12; ++i) {
                const glm::dvec3 p = grid.voxelCenter(i, j, k);
                grid.at(i, j, k) = float(sigmaPerPc * (1.0 + 0.5 * std::sin(2.0 * p.x) * std::cos(1.5 * p.y)));
            }
    auto s = std::make_unique<OwnedScene>();
    s->pyramid = std::make_unique<volumes::DustPyramid>(std::move(grid), 1, budget);
    const glm::dvec3 star{0.2, 0.1, -0.1};
    s->illumination = std::make_unique<volumes::StarIllumination>(*s->pyramid, star, budget);
    s->scene.dust = s->pyramid.get();
    s->scene.stars.push_back({star, {1.0, 2.0, 3.0}, s->illumination.get()});
    s->scene.optics.albedo = albedo;
    s->scene.optics.extinctionRatio = optics::channelExtinctionRatios(3.1);
    static const optics::ScatteringTable dummy;  // the reference reads no table; validate() wants one
    s->scene.optics.table = &dummy;
    return s;
}

// Exact single scattering along a ray by fine quadrature, with the depths from the volumes
// library's brute-force ray march (independent of the reference's tracking).
optics::Rgb singleScattering(const render::RenderScene& scene, const optics::PhaseFunction& phase,
                             glm::dvec3 o, glm::dvec3 d, double length, int n = 400) {
    const volumes::DustGrid& dust = scene.dust->level(0);
    const double ds = length / n, a = scene.optics.albedo;
    const double k[3] = {scene.optics.extinctionRatio.r, scene.optics.extinctionRatio.g, scene.optics.extinctionRatio.b};
    const optics::Rgb& phi = scene.stars[0].luminosity;
    const double lum[3] = {phi.r, phi.g, phi.b};
    double out[3] = {0, 0, 0};
    for (int i = 0; i < n; ++i) {
        const glm::dvec3 x = o + (i + 0.5) * ds * d;
        const glm::dvec3 toX = x - scene.stars[0].position;
        const double r2 = glm::dot(toX, toX);
        const double mu = glm::dot(toX, -d) / std::sqrt(r2);
        const double tauCam = volumes::rayMarchDepth(dust, o, x, 8.0);
        const double tauStar = volumes::rayMarchDepth(dust, scene.stars[0].position, x, 8.0);
        for (int c = 0; c < 3; ++c)
            out[c] += k[c] * double(dust.sample(x)) * phase.pdf(mu) / (2 * std::numbers::pi) * lum[c] /
                      (4 * std::numbers::pi * r2) * std::exp(-k[c] * (tauCam + tauStar) / a) * ds;
    }
    return {out[0], out[1], out[2]};
}

}  // namespace

TEST(ReferenceRender, ThinDustIsExactSingleScattering) {
    // τ_sct ≈ 0.01 across the box: multiple scattering adds about a·τ_ext ≈ 1% at most; allow that
    // on top of the 4σ statistical tolerance.
    auto s = thinScene(0.005, 0.6);
    const optics::HenyeyGreenstein phase(0.6);
    const glm::dvec3 o{0.0, 0.0, 3.0};
    for (const glm::dvec3 target : {glm::dvec3{0.45, 0.1, -0.1}, glm::dvec3{0.5, -0.3, 0.0}, glm::dvec3{-0.6, 0.4, 0.5}}) {
        const glm::dvec3 d = glm::normalize(target - o);
        // The ray crosses the box between its entry and exit; the quadrature covers the same span.
        double t0 = 0, t1 = 0;
        {
            t0 = 0.0;
            t1 = 1e30;
            for (int ax = 0; ax < 3; ++ax) {
                double ta = (-1 - o[ax]) / d[ax], tb = (1 - o[ax]) / d[ax];
                if (ta > tb) std::swap(ta, tb);
                t0 = std::max(t0, ta), t1 = std::min(t1, tb);
            }
        }
        const optics::Rgb ss = singleScattering(s->scene, phase, o + t0 * d, d, t1 - t0);
        const ReferenceRay ref = traceReferenceRay(s->scene, phase, o, d, 20000, 3);
        SCOPED_TRACE(target.x);
        EXPECT_NEAR(ref.mean.r, ss.r, 4 * ref.standardError.r + 0.01 * ss.r);
        EXPECT_NEAR(ref.mean.g, ss.g, 4 * ref.standardError.g + 0.01 * ss.g);
        EXPECT_NEAR(ref.mean.b, ss.b, 4 * ref.standardError.b + 0.01 * ss.b);
        EXPECT_LT(ref.standardError.g, 0.05 * ss.g);  // the test has power
    }
}

TEST(ReferenceRender, NextToAStarIsExactSingleScattering) {
    // Rays that pass the star at b = 0.02, 0.005 and 0.00125 pc, where the single-scattered light
    // peaks as 1/b (the line integral of 1/r²): the equiangular samples (path_tracer.h) must
    // resolve the peak without bias. The quadrature's step, 2e-4 pc, is at least 6 steps per b
    // (the midpoint rule on the Lorentzian 1/(b² + s²) errs by about e^(−2πb/h), below 1e-16).
    // The 1% allowance is the multiple scattering of the thin test (as above).
    auto s = thinScene(0.005, 0.6);
    const optics::HenyeyGreenstein phase(0.6);
    const glm::dvec3 star = s->scene.stars[0].position;
    const glm::dvec3 o{0.0, 0.0, 3.0};
    std::vector<double> relativeError;
    for (const double b : {0.02, 0.005, 0.00125}) {
        // Aim past the star at distance b, perpendicular in x.
        const glm::dvec3 axis = glm::normalize(star - o);
        const glm::dvec3 side = glm::normalize(glm::cross(axis, glm::dvec3(0, 1, 0)));
        const glm::dvec3 d = glm::normalize(star + b * side - o);
        double t0 = 0, t1 = 0;
        ASSERT_TRUE(s->scene.dust->level(0).box().clipRay(o, d, t0, t1));
        const optics::Rgb ss = singleScattering(s->scene, phase, o + t0 * d, d, t1 - t0, int((t1 - t0) / 2e-4));
        const ReferenceRay ref = traceReferenceRay(s->scene, phase, o, d, 4000, 5);
        SCOPED_TRACE(b);
        EXPECT_NEAR(ref.mean.r, ss.r, 4 * ref.standardError.r + 0.01 * ss.r);
        EXPECT_NEAR(ref.mean.g, ss.g, 4 * ref.standardError.g + 0.01 * ss.g);
        EXPECT_NEAR(ref.mean.b, ss.b, 4 * ref.standardError.b + 0.01 * ss.b);
        EXPECT_LT(ref.standardError.g, 0.05 * ss.g);  // the test has power
        relativeError.push_back(ref.standardError.g / ss.g);
        RecordProperty("b " + std::to_string(b) + " reference / exact (V)", std::to_string(ref.mean.g / ss.g));
        RecordProperty("b " + std::to_string(b) + " relative standard error (V)", std::to_string(ref.standardError.g / ss.g));
    }
    // With the equiangular samples the error grows slower than the 1/r² tail of next-event
    // estimation from points: that weighs a point at r by 1/r², so its relative variance grows as
    // 1/b and its relative error as 1/√b, 2× per 4× nearer ray. Measured: 0.69%, 0.95%, 1.19%
    // (1.38× then 1.25×, the equiangular bound taking over). 1.6 leaves room for the standard
    // errors' own spread (a few percent at 4000 paths).
    EXPECT_LT(relativeError[1], 1.6 * relativeError[0]);
    EXPECT_LT(relativeError[2], 1.6 * relativeError[1]);
}

TEST(ReferenceRender, DeterministicWhateverTheThreadCount) {
    auto s = thinScene(2.0, 0.8);
    const optics::HenyeyGreenstein phase(0.3);
    const render::View view = render::perspectiveView({{0.0, 0.0, 3.0}, glm::dmat3(1.0)}, 50, 12, 10);
    ReferenceSettings settings{.samplesPerPixel = 8, .seed = 9};
    ReferenceImage one, two;
    tbb::task_arena(1).execute([&] { one = renderReference(s->scene, phase, view, settings); });
    tbb::task_arena(2).execute([&] { two = renderReference(s->scene, phase, view, settings); });
    EXPECT_EQ(one.radiance.pixels, two.radiance.pixels);
    EXPECT_EQ(one.standardError.pixels, two.standardError.pixels);
    settings.seed = 10;
    const ReferenceImage other = renderReference(s->scene, phase, view, settings);
    EXPECT_NE(one.radiance.pixels, other.radiance.pixels);
}

// relativeNoise: the 90th percentile of |standard error| / |L| over the lit pixels (|L| ≥ 5% of
// the 99th percentile). 80 lit pixels (L = 1 in each channel): 76 with relative error 1%, 4 with
// 20%; 20 dark ones (L = 0.01, error 100×) left out. The 90th percentile of the 80 is 1%.
TEST(ReferenceRender, TheNoiseIsThatOfTheLitPixels) {
    ReferenceImage img;
    img.radiance = image::Image(10, 10, {"R", "G", "B"});
    img.standardError = img.radiance;
    for (int y = 0; y < 10; ++y)
        for (int x = 0; x < 10; ++x) {
            const int i = y * 10 + x;
            const bool dark = i >= 80;
            for (std::size_t c = 0; c < 3; ++c) {
                img.radiance.at(x, y, c) = dark ? 0.01f : 1.0f;
                img.standardError.at(x, y, c) = dark ? 1.0f : i < 4 ? 0.2f : 0.01f;
            }
        }
    EXPECT_NEAR(relativeNoise(img, {0, 0, 10, 10}), 0.01, 1e-6);
    // Only the rows with the noisy pixels and the dark ones: 6 lit pixels (4 at 20%), 20 dark.
    EXPECT_NEAR(relativeNoise(img, {0, 0, 10, 1}), 0.2, 1e-6);
    EXPECT_EQ(relativeNoise(img, {0, 8, 10, 10}), relativeNoise(img, {0, 8, 10, 10}));
}

// renderReferenceToNoise (quality: reference): the passes stop once the noise is under the
// target; the pooled image agrees with one independent render of as many paths within the
// statistics; it is the same on a second run. The star is behind the dust (τ ≈ 1 across the
// box): next-event estimation from collisions close to a point star has a heavy tail (the 1/r²
// of the connection), which makes a star inside the dust need 10⁴ paths for 25% here.
TEST(ReferenceRender, RendersDownToANoiseTarget) {
    auto s = thinScene(0.5, 0.8);
    s->scene.stars[0].position = {0.0, 0.0, -2.5};
    const optics::HenyeyGreenstein phase(0.3);
    const render::View view = render::perspectiveView({{0.0, 0.0, 3.0}, glm::dmat3(1.0)}, 50, 16, 12);
    const ReferenceSettings settings{.seed = 5};
    const NoiseTarget target{.relative = 0.1, .firstSamples = 4, .maxSamples = 4096};
    std::vector<std::pair<int, double>> passes;
    const ProgressiveReference r =
        renderReferenceToNoise(s->scene, phase, view, settings, target, [&](int n, double noise) { passes.emplace_back(n, noise); });
    ASSERT_TRUE(r.met);
    EXPECT_LE(r.noise, 0.1);
    ASSERT_GE(passes.size(), 2u) << "the first pass of 4 paths is not enough: the test has power";
    EXPECT_GT(passes.front().second, 0.1);
    EXPECT_EQ(passes.back().first, r.samplesPerPixel);
    EXPECT_EQ(relativeNoise(r.image, view.region), r.noise);
    for (std::size_t i = 1; i < passes.size(); ++i) EXPECT_GE(passes[i].first, 2 * passes[i - 1].first);

    ReferenceSettings other{.samplesPerPixel = r.samplesPerPixel, .seed = 1000};
    const ReferenceImage single = renderReference(s->scene, phase, view, other);
    int far = 0, values = 0;
    for (std::size_t i = 0; i < single.radiance.pixels.size(); ++i) {
        const double se = std::hypot(double(r.image.standardError.pixels[i]), double(single.standardError.pixels[i]));
        const double d = double(r.image.radiance.pixels[i]) - double(single.radiance.pixels[i]);
        if (se > 0) ++values, far += std::abs(d) > 4 * se;
    }
    ASSERT_GT(values, 400);  // the box covers 12 of the 16 columns: 432 values
    EXPECT_LE(far, values / 100) << "pooled passes and one render differ beyond 4 sigma too often";

    const ProgressiveReference again = renderReferenceToNoise(s->scene, phase, view, settings, target);
    EXPECT_EQ(again.image.radiance.pixels, r.image.radiance.pixels);
    EXPECT_EQ(again.samplesPerPixel, r.samplesPerPixel);
}

// The report's rule (AccuracySizes::referenceTarget): a target that even maxSamples paths would
// not reach by the 1/√n fall stops after the first pass; a caller's measure decides; pass p
// draws with seed + p · seedStride, and the pooled image is exactly the pooling of the passes.
TEST(ReferenceRender, NoiseTargetOutOfReachMeasureAndSeedStride) {
    auto s = thinScene(0.5, 0.8);
    s->scene.stars[0].position = {0.0, 0.0, -2.5};
    const optics::HenyeyGreenstein phase(0.3);
    const render::View view = render::perspectiveView({{0.0, 0.0, 3.0}, glm::dmat3(1.0)}, 50, 16, 12);
    const ReferenceSettings settings{.seed = 5};
    {
        // 1e-4 from a noise of about 50% at 4 paths would need ~10^8 paths.
        const NoiseTarget target{.relative = 1e-4, .firstSamples = 4, .maxSamples = 4096, .stopWhenOutOfReach = true};
        int passes = 0;
        const ProgressiveReference r = renderReferenceToNoise(s->scene, phase, view, settings, target, [&](int, double) { ++passes; });
        EXPECT_EQ(passes, 1);
        EXPECT_TRUE(r.outOfReach);
        EXPECT_FALSE(r.met);
        EXPECT_EQ(r.samplesPerPixel, 4);
    }
    // The V noise of the whole image (referenceNoise), to 5%: two passes at least.
    auto measure = [](const ReferenceImage& img) { return referenceNoise(img, 1); };
    const NoiseTarget target{.relative = 0.05, .firstSamples = 4, .maxSamples = 4096, .measure = measure,
                             .stopWhenOutOfReach = true, .seedStride = 1000};
    std::vector<int> paths;
    const ProgressiveReference r =
        renderReferenceToNoise(s->scene, phase, view, settings, target, [&](int n, double) { paths.push_back(n); });
    ASSERT_TRUE(r.met);
    EXPECT_FALSE(r.outOfReach);
    EXPECT_EQ(r.noise, measure(r.image));
    EXPECT_LE(r.noise, 0.05);
    ASSERT_GE(paths.size(), 2u) << "4 paths reach 5%: the test has no power";
    // Rebuild the first two passes by hand and pool them as renderReferenceToNoise documents.
    const NoiseTarget twoPasses{.relative = 1e-9, .firstSamples = 4, .maxSamples = paths[1], .measure = measure,
                                .seedStride = 1000};
    const ProgressiveReference pooled = renderReferenceToNoise(s->scene, phase, view, settings, twoPasses);
    ASSERT_EQ(pooled.samplesPerPixel, paths[1]);
    const ReferenceImage a = renderReference(s->scene, phase, view, {.samplesPerPixel = 4, .seed = 5});
    const ReferenceImage b = renderReference(s->scene, phase, view, {.samplesPerPixel = paths[1] - 4, .seed = 1005});
    const double n1 = 4, n2 = paths[1] - 4;
    for (std::size_t i = 0; i < a.radiance.pixels.size(); ++i)
        ASSERT_EQ(pooled.image.radiance.pixels[i],
                  float((n1 * double(a.radiance.pixels[i]) + n2 * double(b.radiance.pixels[i])) / (n1 + n2)))
            << i;
    EXPECT_EQ(dustdome::testing::errorOf([&] {
                  renderReferenceToNoise(s->scene, phase, view, settings, {.seedStride = 0});
              }),
              "reference: the noise target's seedStride must be >= 1");
}

// ReferenceSettings::pixelArea: an emitting box with no dust seen whole from 20 pc in 6² pixels,
// whose silhouette cuts the pixels. The image's flux Σ I Ω is then ∫ j dV / r² over the box
// (I = ∫ j ds along each ray), computed here by the midpoint rule. Averaged over the pixels' areas
// the reference gives it within its noise; at the pixels' centres it does not (the quadrature's
// error at a sharp edge, what the sphere scenes' escaping fractions showed: docs/accuracy.md
// "The spheres"). The solid angles are the pixel centres' (View::pixelSolidAngle); over a 7.5°
// view they vary by 0.3% at most across the image and so by far less across a pixel.
TEST(ReferenceRender, PixelAreaGivesTheFluxOfASharpEdgedSource) {
    auto s = thinScene(0.0, 0.6);
    s->scene.stars.clear();
    volumes::EmissionGrid e({4, 4, 4}, {{-1, -1, -1}, {2, 2, 2}}, volumes::MemoryBudget::system(), "emission");
    for (glm::vec3& v : e.values()) v = {1.0f, 1.0f, 1.0f};
    s->scene.emission = &e;
    const optics::HenyeyGreenstein phase(0.6);
    const glm::dvec3 camera{0.13, -0.21, 20.0};
    const render::View view = render::perspectiveView({camera, glm::dmat3(1.0)}, 7.5, 6, 6);
    const int m = 80;
    double exact = 0.0;
    for (int k = 0; k < m; ++k)
        for (int j = 0; j < m; ++j)
            for (int i = 0; i < m; ++i) {
                const glm::dvec3 x = glm::dvec3(-1.0) + 2.0 * (glm::dvec3(i, j, k) + 0.5) / double(m);
                exact += std::pow(2.0 / m, 3) / glm::dot(x - camera, x - camera);
            }
    auto flux = [&](bool area) {
        const ReferenceImage r = renderReference(s->scene, phase, view, {.samplesPerPixel = 4000, .seed = 9, .pixelArea = area});
        double sum = 0.0, var = 0.0;
        for (int y = 0; y < 6; ++y)
            for (int x = 0; x < 6; ++x) {
                const double omega = view.pixelSolidAngle(x, y);
                sum += double(r.radiance.at(x, y, 1)) * omega;
                var += std::pow(double(r.standardError.at(x, y, 1)) * omega, 2);
            }
        return std::pair{sum, std::sqrt(var)};
    };
    const auto [areaSum, areaError] = flux(true);
    const auto [centreSum, centreError] = flux(false);
    EXPECT_NEAR(areaSum, exact, 4.0 * areaError);
    EXPECT_GT(std::abs(centreSum - exact), 4.0 * centreError) << "the centres' quadrature is exact here: no power";
}

TEST(ReferenceRender, EmissionAndInterstellarExtinction) {
    // Emission only (no stars, no dust): the radiance is ∫ j ds along the chord, exactly, dimmed by
    // exp(−k_c τ_ISM). A 2 pc chord through a uniform j = (1, 2, 3)/pc gives (2, 4, 6).
    auto s = thinScene(0.0, 0.6);
    s->scene.stars.clear();
    volumes::EmissionGrid e({4, 4, 4}, {{-1, -1, -1}, {2, 2, 2}}, volumes::MemoryBudget::system(), "emission");
    for (glm::vec3& v : e.values()) v = {1.0f, 2.0f, 3.0f};
    s->scene.emission = &e;
    s->scene.optics.interstellarDepthV = 0.5;
    const optics::HenyeyGreenstein phase(0.6);
    const ReferenceRay r = traceReferenceRay(s->scene, phase, {0.1, 0.2, 5.0}, {0, 0, -1}, 4000, 1);
    const optics::Rgb k = s->scene.optics.extinctionRatio;
    EXPECT_NEAR(r.mean.r, 2.0 * std::exp(-k.r * 0.5), 4 * r.standardError.r + 1e-9);
    EXPECT_NEAR(r.mean.g, 4.0 * std::exp(-k.g * 0.5), 4 * r.standardError.g + 1e-9);
    EXPECT_NEAR(r.mean.b, 6.0 * std::exp(-k.b * 0.5), 4 * r.standardError.b + 1e-9);
}

TEST(ReferenceRender, RejectsNonFiniteDust) {
    auto s = thinScene(1.0, 0.6);
    const_cast<volumes::DustGrid&>(s->pyramid->level(0)).at(3, 0, 0) = std::nanf("");
    const optics::HenyeyGreenstein phase(0.6);
    EXPECT_EQ(dustdome::testing::errorOf([&] { traceReferenceRay(s->scene, phase, {0, 0, 3}, {0, 0, -1}, 1, 1); }),
              "reference: dust voxel 3 is nan; depths must be finite and >= 0");
}

TEST(ReferenceRender, CubeFacesOfAnEmittingBoxMakeADomemaster) {
    // From the centre of a 2 pc box of uniform emission j = (1, 2, 3)/pc and no dust, the radiance
    // in direction d is j times the distance to the wall, exactly: each cube face is checked
    // against it (4σ), and the six faces resample to a finite domemaster (fisheye/) whose centre,
    // the zenith, sees the top wall 1 pc away.
    auto s = thinScene(0.0, 0.6);
    s->scene.stars.clear();
    volumes::EmissionGrid e({4, 4, 4}, {{-1, -1, -1}, {2, 2, 2}}, volumes::MemoryBudget::system(), "emission");
    for (glm::vec3& v : e.values()) v = {1.0f, 2.0f, 3.0f};
    s->scene.emission = &e;
    const optics::HenyeyGreenstein phase(0.6);
    const render::RenderCamera camera{{0.0, 0.0, 0.0}, glm::dmat3(1.0)};
    image::CubeMap cube(8, {"R", "G", "B"});
    for (image::CubeFace f : image::k_cubeFaces) {
        const render::View view = render::cubeFaceView(camera, glm::dmat3(1.0), f, 8);
        const ReferenceImage ref = renderReference(s->scene, phase, view, {.samplesPerPixel = 32, .seed = 3});
        for (int y = 0; y < 8; ++y)
            for (int x = 0; x < 8; ++x) {
                const glm::dvec3 d = view.direction(2.0 * (x + 0.5) / 8 - 1.0, 2.0 * (y + 0.5) / 8 - 1.0);
                const double dist = 1.0 / std::max({std::abs(d.x), std::abs(d.y), std::abs(d.z)});
                for (std::size_t c = 0; c < 3; ++c)
                    ASSERT_NEAR(double(ref.radiance.at(x, y, c)), (double(c) + 1.0) * dist, 4 * double(ref.standardError.at(x, y, c)) + 1e-6)
                        << int(f) << " " << x << "," << y;
            }
        cube.face(f) = ref.radiance;
    }
    const image::Image dome = fisheye::resampleToDomemaster(cube, {.size = 16});
    for (float v : dome.pixels) ASSERT_TRUE(std::isfinite(v));
    EXPECT_NEAR(double(dome.at(8, 8, 1)), 2.0, 0.15);  // within the noise of the four nearest texels
}

TEST(AccuracyReport, ErrorMetricsAreRelativeRmsAndTheReferenceNoise) {
    // fast = 1.1 · reference: 10% in every channel; the noise column is σ/r; identical images
    // give 0 in the display too.
    ReferenceImage ref;
    ref.radiance = image::Image(4, 3, {"R", "G", "B"});
    ref.standardError = image::Image(4, 3, {"R", "G", "B"});
    for (std::size_t i = 0; i < ref.radiance.pixels.size(); ++i) {
        ref.radiance.pixels[i] = 0.1f + 0.01f * float(i);
        ref.standardError.pixels[i] = 0.02f * ref.radiance.pixels[i];
    }
    const color::DisplayTransform display(color::ColorConfig::builtin(), {.premultipliedAlpha = false});
    image::Image fast = ref.radiance;
    EXPECT_EQ(compareToReference(fast, ref, display).display, 0.0);
    for (float& v : fast.pixels) v *= 1.1f;
    const ImageError e = compareToReference(fast, ref, display);
    for (int c = 0; c < 3; ++c) {
        EXPECT_NEAR(e.channel[c], 0.1, 1e-6);
        EXPECT_NEAR(e.noise[c], 0.02, 1e-6);
    }
    EXPECT_GT(e.display, 0.0);
    EXPECT_LT(e.display, 0.1);  // the view compresses: a 10% gain is less than 10% on display
    EXPECT_EQ(dustdome::testing::errorOf([&] { compareToReference(image::Image(2, 2, {"R", "G", "B"}), ref, display); }),
              "accuracy: the fast image is 2x2, the reference 4x3");
}
