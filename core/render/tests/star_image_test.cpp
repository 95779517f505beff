// The stars' point images (render/star_image.h, shaders/render/star_psf.glsl): the profile in
// angle is the documented formula, the flux is the star's at every sub-pixel position, and a
// footprint cut by the image's edge keeps only the part inside. The domemaster's cases (a star
// on a cube corner, dome sizes) are in fisheye/tests/dome_stars_test.cpp and the frame
// pipeline's (sequence/tests/pipeline_test.cpp).
#include "dustdome/render/cpu_renderer.h"
#include "dustdome/render/star_image.h"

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
        for (int x = 0; x < view.width; ++x) f += double(img.at(x, y, c)) * view.pixelSolidAngle(x, y);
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
    auto empty = makeScene(k_box, {4, 4, 4}, [](glm::dvec3) { return 0.0; }, {{{0, 0, 0}, {1, 1, 1}}}, 0.6, 0.6);
    MarchSettings s;
    image::Image img(n, n, {"R", "G", "B"});
    drawStarsCpu(empty->scene, view, s, img);

    const double flux = 1.0 / (4.0 * k_pi * 25.0);
    const double sigma = starPsfCoreSigma(std::sqrt(view.pixelSolidAngle(n / 2, n / 2)));
    EXPECT_NEAR(sigma * sigma, k.coreSigma * k.coreSigma + std::pow(k.pixelFilter * pixel, 2), 1e-3 * sigma * sigma);
    const double haloNorm = haloIntegral();
    // Against the closed forms: H = (1 + θ²/α²)^−β (1 − θ²/θmax²)², G = exp(−θ²/2σ²).
    for (const double t : {0.0, 1e-4, 1e-3, 1e-2, 3e-2}) {
        const double w = 1.0 - (t / k.haloRadius) * (t / k.haloRadius);
        EXPECT_NEAR(starPsfHalo(t), std::pow(1.0 + t * t / (k.haloAlpha * k.haloAlpha), -k.haloBeta) * w * w, 1e-12);
        EXPECT_NEAR(starPsfCore(t, sigma), std::exp(-t * t / (2 * sigma * sigma)), 1e-12);
    }
    EXPECT_EQ(starPsfHalo(k.haloRadius), 0.0);

    const glm::dvec3 toStar = glm::normalize(-camera.position);
    int checked = 0;
    double worst = 0.0;
    for (int y = 0; y < n; ++y)
        for (int x = 0; x < n; ++x) {
            const glm::dvec3 d = view.direction(2.0 * (x + 0.5) / n - 1.0, 2.0 * (y + 0.5) / n - 1.0);
            const double theta = std::atan2(glm::length(glm::cross(d, toStar)), glm::dot(d, toStar));
            const double P = (1.0 - k.haloFraction) * starPsfCore(theta, sigma) / (2.0 * k_pi * sigma * sigma) +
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
        auto empty = makeScene(k_box, {4, 4, 4}, [](glm::dvec3) { return 0.0; }, {{star, {2, 1, 0.5}}}, 0.6, 0.6);
        image::Image img(n, n, {"R", "G", "B"});
        drawStarsCpu(empty->scene, view, s, img);
        const double d2 = glm::dot(star - view.camera.position, star - view.camera.position);
        for (std::size_t c = 0; c < 3; ++c) {
            const double expected = (c == 0 ? 2.0 : c == 1 ? 1.0 : 0.5) / (4 * k_pi * d2);
            EXPECT_NEAR(imageFlux(img, view, c), expected, 1e-5 * expected) << "step " << step << " channel " << c;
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
    auto onEdge = makeScene(k_box, {4, 4, 4}, [](glm::dvec3) { return 0.0; }, {{{-halfWidthPc, 0, 0}}}, 0.6, 0.6);
    image::Image img(n, n, {"R", "G", "B"});
    drawStarsCpu(onEdge->scene, view, MarchSettings{}, img);
    const double expected = 1.0 / (4 * k_pi * (25.0 + halfWidthPc * halfWidthPc));
    // Symmetric about the edge to the projection's change of scale over θ_max (≈ 0.1% here).
    EXPECT_NEAR(imageFlux(img, view, 1), 0.5 * expected, 0.01 * expected);
}

}  // namespace
}  // namespace dustdome::render
