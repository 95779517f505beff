// The stars' point images (render/star_image.h, shaders/render/star_psf.glsl): the profile in
// angle is the documented formula, the flux is the star's at every sub-pixel position, and a
// footprint cut by the image's edge keeps only the part inside. The domemaster's cases (a star
// on a cube corner, dome sizes) are in fisheye/tests/dome_stars_test.cpp and the frame
// pipeline's (sequence/tests/pipeline_test.cpp).
#include "dustdome/render/star_image.h"
#include "dustdome/render/cpu_renderer.h"

#include "test_scenes.h"

#include <gtest/gtest.h>

#include <glm/geometric.hpp>

#include <cmath>
#include <numbers>

namespace dustdome::render {
namespace {
using testing::makeScene;
constexpr double k_pi = std::numbers::pi;
const volumes::Box k_box{{-1, -1, -1}, {2, 2, 2}};

// Σ L_c Ω over the image: the flux the image carries in channel c.
double imageFlux(const image::Image& img, const View& view, std::size_t c) {
    double f = 0.0;
    for (int y = 0; y < view.height; ++y)
        for (int x = 0; x < view.width; ++x)
            f += double(img.at(x, y, c)) * view.pixelSolidAngle(x, y);
    return f;
}

// ∫ H dΩ = 2π ∫_0^θmax H(θ) sin θ dθ, by composite Simpson over 4000 intervals (H is smooth; the
// error is far below 1e-6 relative).
double haloIntegral() {
    const double R = starPsfConstants().haloRadius;
    constexpr int n = 4000;
    const double h = R / n;
    double s = 0.0;
    for (int i = 0; i <= n; ++i) {
        const double t = i * h;
        const double w = (i == 0 || i == n) ? 1.0 : (i % 2 ? 4.0 : 2.0);
        s += w * starPsfHalo(t) * std::sin(t);
    }
    return 2.0 * k_pi * s * h / 3.0;
}

TEST(StarImage, TheProfileIsTheDocumentedFunctionOfAngle) {
    // A star at the centre of a 512² perspective image of 4.3° (0.5 arcmin pixels, so that the
    // core, σ ≈ 3 pixels, and the glare, α = 20 pixels, are well resolved and their discrete sums
    // equal their integrals): each pixel's radiance over the flux is
    //     P(θ) = (1 − h) G(θ) / (2πσ²) + h H(θ) / ∫H dΩ
    // with θ the angle between the pixel's direction and the star's and G, H, σ the formulas of
    // star_psf.glsl, checked here against the closed forms written out again.
    const StarPsfConstants k = starPsfConstants();
    const double pixel = 0.5 / 60.0 * k_pi / 180.0;
    const int n = 512;
    const double fov = 2.0 * std::atan(0.5 * n * std::tan(pixel)) * 180.0 / k_pi;
    const RenderCamera camera{{0, 0, 5}, glm::dmat3(1.0)};
    const View view = perspectiveView(camera, fov, n, n);
    auto empty = makeScene(
        k_box, {4, 4, 4}, [](glm::dvec3) { return 0.0; }, {{{0, 0, 0}, {1, 1, 1}}}, 0.6, 0.6);
    MarchSettings s;
    image::Image img(n, n, {"R", "G", "B"});
    drawStarsCpu(empty->scene, view, s, img);

    const double flux = 1.0 / (4.0 * k_pi * 25.0);
    const double sigma = starPsfCoreSigma(std::sqrt(view.pixelSolidAngle(n / 2, n / 2)));
    EXPECT_NEAR(sigma * sigma, k.coreSigma * k.coreSigma + std::pow(k.pixelFilter * pixel, 2),
                1e-3 * sigma * sigma);
    const double haloNorm = haloIntegral();
    // Against the closed forms: H = (1 + θ²/α²)^−β (1 − θ²/θmax²)², G = exp(−θ²/2σ²).
    for (const double t : {0.0, 1e-4, 1e-3, 1e-2, 3e-2}) {
        const double w = 1.0 - (t / k.haloRadius) * (t / k.haloRadius);
        EXPECT_NEAR(starPsfHalo(t),
                    std::pow(1.0 + t * t / (k.haloAlpha * k.haloAlpha), -k.haloBeta) * w * w,
                    1e-12);
        EXPECT_NEAR(starPsfCore(t, sigma), std::exp(-t * t / (2 * sigma * sigma)), 1e-12);
    }
    EXPECT_EQ(starPsfHalo(k.haloRadius), 0.0);

    const glm::dvec3 toStar = glm::normalize(-camera.position);
    int checked = 0;
    double worst = 0.0;
    for (int y = 0; y < n; ++y)
        for (int x = 0; x < n; ++x) {
            const glm::dvec3 d =
                view.direction(2.0 * (x + 0.5) / n - 1.0, 2.0 * (y + 0.5) / n - 1.0);
            const double theta =
                std::atan2(glm::length(glm::cross(d, toStar)), glm::dot(d, toStar));
            const double P =
                (1.0 - k.haloFraction) * starPsfCore(theta, sigma) / (2.0 * k_pi * sigma * sigma) +
                k.haloFraction * starPsfHalo(theta) / haloNorm;
            const double got = double(img.at(x, y, 1)) / flux;
            if (theta >= k.haloRadius) {
                ASSERT_EQ(img.at(x, y, 1), 0.0f) << "beyond θ_max at " << x << ", " << y;
                continue;
            }
            // The discrete sums are the integrals to the midpoint rule's O((Δ/α)²/24) ≈ 1e-4 and
            // the Gaussian's 2πσ² to its sphere's (1 − σ²/3) ≈ 1 − 6e-9; the image holds floats.
            // Where P is below 1e-9 of its peak the float's absolute rounding is what remains.
            if (P < 1e-9 * (1.0 / (2.0 * k_pi * sigma * sigma))) continue;
            worst = std::max(worst, std::abs(got / P - 1.0));
            ++checked;
        }
    EXPECT_GT(checked, 100000);
    EXPECT_LT(worst, 1e-3);
}

TEST(StarImage, TheFluxIsExactAtEverySubPixelPosition) {
    // A star drifting across a pixel in 1/8-pixel steps on a coarse image (20 arcmin pixels: the
    // core is about half a pixel wide, the case where a point-sampled footprint would flicker):
    // Σ L Ω is Φ/(4π d²) in every frame, to the float sums' rounding, and the peak pixel changes
    // smoothly (no frame with most of the light in one pixel and the next spread over four).
    const int n = 64;
    const View view = perspectiveView({{0, 0, 5}, glm::dmat3(1.0)}, 64 * 20.0 / 60.0, n, n);
    const double pixelPc = 5.0 * std::tan(20.0 / 60.0 * k_pi / 180.0);
    MarchSettings s;
    for (int step = 0; step <= 8; ++step) {
        const glm::dvec3 star{pixelPc * (0.3 + step / 8.0), pixelPc * 0.2 * step / 8.0, 0.0};
        auto empty = makeScene(
            k_box, {4, 4, 4}, [](glm::dvec3) { return 0.0; }, {{star, {2, 1, 0.5}}}, 0.6, 0.6);
        image::Image img(n, n, {"R", "G", "B"});
        drawStarsCpu(empty->scene, view, s, img);
        const double d2 = glm::dot(star - view.camera.position, star - view.camera.position);
        for (std::size_t c = 0; c < 3; ++c) {
            const double expected = (c == 0 ? 2.0 : c == 1 ? 1.0 : 0.5) / (4 * k_pi * d2);
            EXPECT_NEAR(imageFlux(img, view, c), expected, 1e-5 * expected)
                << "step " << step << " channel " << c;
        }
    }
}

TEST(StarImage, AFootprintCutByTheImageEdgeKeepsOnlyThePartInside) {
    // The star exactly on the image's left edge: the sums run over the footprint's pixels beyond
    // the edge too (a linear view's projection extends there), so the image keeps about half the
    // flux, as the part of the sky it shows holds, not all of it piled into the visible half.
    const int n = 128;
    const View view = perspectiveView({{0, 0, 5}, glm::dmat3(1.0)}, 128 * 5.0 / 60.0, n, n);
    const double halfWidthPc = 5.0 * std::tan(0.5 * 128 * 5.0 / 60.0 * k_pi / 180.0) * 1.0;
    auto onEdge = makeScene(
        k_box, {4, 4, 4}, [](glm::dvec3) { return 0.0; }, {{{-halfWidthPc, 0, 0}}}, 0.6, 0.6);
    image::Image img(n, n, {"R", "G", "B"});
    drawStarsCpu(onEdge->scene, view, MarchSettings{}, img);
    const double expected = 1.0 / (4 * k_pi * (25.0 + halfWidthPc * halfWidthPc));
    // Symmetric about the edge to the projection's change of scale over θ_max (≈ 0.1% here).
    EXPECT_NEAR(imageFlux(img, view, 1), 0.5 * expected, 0.01 * expected);
}

TEST(StarImage, AStarFarOffALinearViewsAxisIsNotSetUpWhereNoPixelIsWithinItsRadius) {
    // The bug this catches: on a 1920 × 1080 perspective image (60° high: 49° from the axis to
    // a corner), a show star 88° off the axis (its whole 4° glare, part of it behind the image
    // plane) projects far past the edge, and its footprint's box, grown by the scale at the star
    // where the rim is not shown and clamped to three times the image each way, took 5760 × 3240
    // pixels that the CPU visited and the GPU's drawing kept shapes for (5.8 GB for the sky
    // example: out of memory), though no pixel of the image is within 4° of it. Now it is not
    // set up; a star whose glare reaches in from just past the edge still is, and keeps the
    // part of its flux that the image shows.
    const View view = perspectiveView({{0, 0, 0}, glm::dmat3(1.0)}, 60.0, 1920, 1080);
    const double a = 88.0 * k_pi / 180.0;
    PointSetup setup;
    EXPECT_FALSE(pointSetup(view, {std::sin(a), 0.0, -std::cos(a)}, {1, 1, 1}, PointFootprint{}, setup));
    // Past the right edge (46.8° from the axis horizontally) by 2°: its glare reaches 2° in.
    const double b = (std::atan(std::tan(30.0 * k_pi / 180.0) * 1920.0 / 1080.0) * 180.0 / k_pi + 2.0) * k_pi / 180.0;
    const glm::dvec3 past{std::sin(b), 0.0, -std::cos(b)};
    ASSERT_TRUE(pointSetup(view, past, {1, 1, 1}, PointFootprint{}, setup));
    EXPECT_LE(std::size_t(setup.box.x1 - setup.box.x0) * std::size_t(setup.box.y1 - setup.box.y0), std::size_t(500000));
    StarImage img;
    ASSERT_TRUE(pointImage(view, past, {1, 1, 1}, PointFootprint{}, img));
    double f = 0.0;
    for (int y = img.rect.y0; y < img.rect.y1; ++y)
        for (int x = img.rect.x0; x < img.rect.x1; ++x) f += double(img.at(x, y, 1)) * view.pixelSolidAngle(x, y);
    EXPECT_GT(f, 0.0);
    EXPECT_LT(f, 0.08);  // the glare's part only (h = 8% of the flux), the core outside
}

// A perspective view with pixels of about 2.64 arcmin at its centre, those of a 4K domemaster
// (π/4096 rad), n² pixels, looking along −z from the origin.
View fourKPixels(int n) {
    const double pixel = k_pi / 4096.0;
    const double fov = 2.0 * std::atan(0.5 * n * std::tan(pixel)) * 180.0 / k_pi;
    return perspectiveView({{0, 0, 0}, glm::dmat3(1.0)}, fov, n, n);
}

// Σ L_c Ω over a point's image.
double pointFlux(const StarImage& img, const View& view, int c) {
    double f = 0.0;
    for (int y = img.rect.y0; y < img.rect.y1; ++y)
        for (int x = img.rect.x0; x < img.rect.x1; ++x)
            f += double(img.at(x, y, c)) * view.pixelSolidAngle(x, y);
    return f;
}

TEST(StarImage, AFaintStarsShortFootprintKeepsItsFluxAtEverySubPixelPosition) {
    // minRadiance 1 and a star whose core peaks at about 10 (a V ≈ 9 star at the sky example's
    // exposure): its glare is below minRadiance everywhere, so none is drawn (radius 0) and all its
    // flux is in a core cut at ≈ 3σ, a few pixels. Drifting by 1/8 pixel: Σ L Ω is the flux to
    // the float image's rounding (1e-5), so frame to frame far within 1%, and the image's centroid
    // follows the star (the core is renormalized over the pixels within the cut, symmetric about
    // the star to a pixel's staircase: 0.05 pixel).
    const int n = 64;
    const View view = fourKPixels(n);
    const double sigma = starPsfCoreSigma(std::sqrt(view.pixelSolidAngle(n / 2, n / 2)));
    const double flux = 10.0 * 2.0 * k_pi * sigma * sigma / (1.0 - starPsfConstants().haloFraction);
    const PointFootprint cut{1.0};
    ASSERT_EQ(pointHaloRadius(flux, cut.minRadiance), 0.0);
    const double pixel = k_pi / 4096.0;
    for (int step = 0; step <= 8; ++step) {
        const double ax = (0.3 + step / 8.0) * pixel, ay = 0.2 * step / 8.0 * pixel;
        const glm::dvec3 dir = glm::normalize(glm::dvec3(std::tan(ax), -std::tan(ay), -1.0));
        StarImage img;
        ASSERT_TRUE(pointImage(view, dir, {2.0 * flux, flux, 0.5 * flux}, cut, img));
        EXPECT_LE((img.rect.x1 - img.rect.x0) * (img.rect.y1 - img.rect.y0), 100)
            << "a few pixels of core";
        for (int c = 0; c < 3; ++c) {
            const double expected = (c == 0 ? 2.0 : c == 1 ? 1.0 : 0.5) * flux;
            EXPECT_NEAR(pointFlux(img, view, c), expected, 1e-5 * expected)
                << "step " << step << " channel " << c;
        }
        double sx = 0.0, sy = 0.0, sw = 0.0;
        for (int y = img.rect.y0; y < img.rect.y1; ++y)
            for (int x = img.rect.x0; x < img.rect.x1; ++x) {
                const double w = img.at(x, y, 1);
                sx += w * (x + 0.5), sy += w * (y + 0.5), sw += w;
            }
        double u, v;
        ASSERT_TRUE(view.project(dir, u, v));
        EXPECT_NEAR(sx / sw, (u + 1.0) * 0.5 * n, 0.05) << "step " << step;
        EXPECT_NEAR(sy / sw, (v + 1.0) * 0.5 * n, 0.05) << "step " << step;
    }
}

TEST(StarImage, TheGlaresRadiusGrowsWithBrightnessAndEndsWhereItsRadianceIsTheThreshold) {
    // Fluxes over twelve decades at minRadiance 1: the glare's radius never shrinks, is 0 for the
    // faintest, θ_max for a very bright one (the taper takes H to 0 there), and where it is cut the
    // glare's radiance there, h F H(θ) / ∫H dΩ, is at most minRadiance, and above it one table step
    // (θ_max / 4096) in. Each image carries its flux (1e-5) and its footprint grows with it.
    const StarPsfConstants k = starPsfConstants();
    const double norm = haloIntegral();
    const int n = 256;
    const View view = fourKPixels(n);
    const glm::dvec3 dir{0.0, 0.0, -1.0};
    double previous = -1.0;
    long previousArea = 0;
    for (double lg = -6.0; lg <= 6.0; lg += 0.5) {
        const double flux = std::pow(10.0, lg);
        const double r = pointHaloRadius(flux, 1.0);
        EXPECT_GE(r, previous) << "flux " << flux;
        previous = r;
        if (r > 0.0 && r < k.haloRadius) {
            EXPECT_LE(k.haloFraction * flux * starPsfHalo(r) / norm, 1.0 * (1.0 + 1e-3)) << flux;
            EXPECT_GT(k.haloFraction * flux * starPsfHalo(r - k.haloRadius / 4096.0) / norm, 1.0)
                << flux;
        }
        StarImage img;
        ASSERT_TRUE(pointImage(view, dir, {flux, flux, flux}, PointFootprint{1.0}, img));
        const long area = long(img.rect.x1 - img.rect.x0) * long(img.rect.y1 - img.rect.y0);
        EXPECT_GE(area, previousArea) << "flux " << flux;
        previousArea = area;
        EXPECT_NEAR(pointFlux(img, view, 1), flux, 1e-5 * flux) << "flux " << flux;
    }
    EXPECT_EQ(pointHaloRadius(1e-6, 1.0), 0.0);
    EXPECT_EQ(pointHaloRadius(1e9, 1.0), k.haloRadius)
        << "the taper: only a very bright glare reaches θ_max";
    EXPECT_EQ(pointHaloRadius(1e-6, 0.0), k.haloRadius) << "no threshold: the whole glare";
}

TEST(StarImage, ABrightStarsImageIsUnchangedByTheCut) {
    // A star whose glare stays above minRadiance out to θ_max: drawn with the cut, every pixel is
    // that of the whole function (PointFootprint{}) to below minRadiance (the core, cut where it
    // falls below minRadiance, is renormalized by 1 + O(minRadiance / peak)), and the flux is the
    // same.
    const int n = 256;
    const View view = fourKPixels(n);
    const glm::dvec3 dir = glm::normalize(glm::dvec3(0.01, 0.02, -1.0));
    const double minRadiance = 1.0, flux = 1e9;
    ASSERT_EQ(pointHaloRadius(flux, minRadiance), starPsfConstants().haloRadius);
    StarImage full, cut;
    ASSERT_TRUE(pointImage(view, dir, {flux, flux, flux}, PointFootprint{}, full));
    ASSERT_TRUE(pointImage(view, dir, {flux, flux, flux}, PointFootprint{minRadiance}, cut));
    ASSERT_EQ(full.rect.x0, cut.rect.x0);
    ASSERT_EQ(full.rect.y0, cut.rect.y0);
    ASSERT_EQ(full.rect.x1, cut.rect.x1);
    ASSERT_EQ(full.rect.y1, cut.rect.y1);
    double worst = 0.0, peak = 0.0;
    for (int y = full.rect.y0; y < full.rect.y1; ++y)
        for (int x = full.rect.x0; x < full.rect.x1; ++x) {
            const double a = full.at(x, y, 1), b = cut.at(x, y, 1);
            peak = std::max(peak, a);
            worst = std::max(
                worst, std::abs(a - b) - 1e-6 * a);  // 1e-6: the floats and the renormalization
        }
    EXPECT_GT(peak, 1e6 * minRadiance);
    EXPECT_LT(worst, minRadiance);
    EXPECT_NEAR(pointFlux(cut, view, 1), pointFlux(full, view, 1), 1e-6 * flux);
}

TEST(StarImage, AGlareCeilingKeepsTheHaloBelowItInTheStarsColourAndTheFluxInTheCore) {
    // A star far brighter than the display (its linear glare ~1e4 × the ceiling M at 0.5°): with
    // PointFootprint::glareCeiling the glare outside the core (where the core adds less than
    // 1e-6 M) is the documented M (1 − e^(−k H(θ))), k = k_glarePeakOverCeiling, in its brightest
    // channel, so never above M and falling smoothly with θ; each pixel keeps the star's colour
    // ratios; and the image carries the star's whole flux in every channel.
    const int n = 256;
    const View view = fourKPixels(n);
    const glm::dvec3 dir = glm::normalize(glm::dvec3(0.01, 0.02, -1.0));
    const optics::Rgb flux{4e8, 1e8, 2e8};
    const double M = 1.0;
    StarImage linear, soft;
    ASSERT_TRUE(pointImage(view, dir, flux, PointFootprint{}, linear));
    ASSERT_TRUE(pointImage(view, dir, flux, PointFootprint{0.0, M}, soft));
    ASSERT_EQ(linear.rect.x0, soft.rect.x0);
    ASSERT_EQ(linear.rect.x1, soft.rect.x1);
    const double sigma = starPsfCoreSigma(std::sqrt(view.pixelSolidAngle(n / 2, n / 2)));
    // Beyond this the core, even holding the whole flux, adds less than 1e-6 M.
    const double coreRadius = pointCoreRadius(flux.r / (1.0 - starPsfConstants().haloFraction), sigma, 1e-6 * M);
    int checked = 0, above = 0;
    double brightestLinear = 0.0, worst = 0.0;
    for (int y = soft.rect.y0; y < soft.rect.y1; ++y)
        for (int x = soft.rect.x0; x < soft.rect.x1; ++x) {
            const double u = 2.0 * (x + 0.5) / n - 1.0, v = 2.0 * (y + 0.5) / n - 1.0;
            glm::dvec3 d;
            if (!view.directionPastEdge(u, v, d)) continue;
            const double theta = std::acos(std::clamp(glm::dot(d, dir), -1.0, 1.0));
            if (theta < coreRadius) continue;  // the core, which may saturate
            const double r = double(soft.at(x, y, 0)), g = double(soft.at(x, y, 1)), b = double(soft.at(x, y, 2));
            brightestLinear = std::max(brightestLinear, double(linear.at(x, y, 0)));
            if (r > M * (1.0 + 1e-5)) ++above;
            const double expected = -M * std::expm1(-k_glarePeakOverCeiling * starPsfHalo(theta));
            worst = std::max(worst, std::abs(r - expected));
            ++checked;
            if (r > 0.0) {
                EXPECT_NEAR(g / r, 0.25, 1e-5) << x << "," << y;
                EXPECT_NEAR(b / r, 0.5, 1e-5) << x << "," << y;
            }
        }
    EXPECT_GT(brightestLinear, 1e3 * M);  // the case tested: a glare far above the ceiling
    EXPECT_GT(checked, 1000);
    EXPECT_EQ(above, 0);
    EXPECT_LT(worst, 1e-5 * M);  // float pixels; the core's share is below 1e-6 M
    EXPECT_NEAR(pointFlux(soft, view, 0), pointFlux(linear, view, 0), 1e-5 * flux.r);
    EXPECT_NEAR(pointFlux(soft, view, 1), pointFlux(linear, view, 1), 1e-5 * flux.g);
    EXPECT_NEAR(pointFlux(soft, view, 2), pointFlux(linear, view, 2), 1e-5 * flux.b);
}

}  // namespace
}  // namespace dustdome::render
