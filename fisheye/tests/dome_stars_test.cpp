// Stars drawn on the domemaster itself (render/star_image.h on fisheye::domemasterView, as the
// frame pipeline draws them after resampling): the flux a dome frame carries is the star's at
// every dome size, at every sub-pixel position, and wherever the star is on the dome; near the
// rim, only the part of the footprint inside the circle is shown.
#include "dustdome/fisheye/domemaster.h"
#include "dustdome/fisheye/guides.h"
#include "dustdome/fisheye/domemaster_rays.h"
#include "dustdome/render/cpu_renderer.h"
#include "dustdome/render/star_image.h"

#include "test_scenes.h"

#include <gtest/gtest.h>

#include <glm/geometric.hpp>
#include <glm/matrix.hpp>

#include <cmath>
#include <numbers>

using namespace dustdome;
using namespace dustdome::render::testing;

namespace {
constexpr double k_pi = std::numbers::pi;
constexpr double k_degree = k_pi / 180.0;

// The dome-space direction at elevation e above the horizon and azimuth a from the front toward
// the right (fisheye/guides.h).
glm::dvec3 domeDirection(double elevationDeg, double azimuthDeg) { return fisheye::domeDirectionAt(elevationDeg, azimuthDeg); }

struct DomeStar {
    double flux = 0.0;  // Σ L_V Ω over the frame
    double expected = 0.0;
};

// A star 4 pc away in dome-space direction d (a camera at the origin with identity orientation,
// tilt 0: dome space is camera space), drawn on a size² domemaster. No dust.
DomeStar drawOnDome(int size, const glm::dvec3& d, double rimFeather = 0.0) {
    fisheye::DomemasterSpec spec;
    spec.size = size;
    spec.rimFeather = rimFeather;
    const render::RenderCamera camera{{0, 0, 0}, glm::dmat3(1.0)};
    const render::View view = fisheye::domemasterView(camera, spec);
    const glm::dvec3 position = 4.0 * glm::normalize(glm::transpose(fisheye::domeFromCamera(spec)) * d);
    auto empty = makeScene({{10, 10, 10}, {1, 1, 1}}, {2, 2, 2}, [](glm::dvec3) { return 0.0; },
                           {{position, {1, 1, 1}}}, 0.6, 0.6);
    image::Image img(size, size, {"R", "G", "B"});
    render::drawStarsCpu(empty->scene, view, render::MarchSettings{}, img);
    DomeStar out;
    for (int y = 0; y < size; ++y)
        for (int x = 0; x < size; ++x) out.flux += double(img.at(x, y, 1)) * view.pixelSolidAngle(x, y);
    out.expected = 1.0 / (4.0 * k_pi * 16.0);
    return out;
}

}  // namespace

TEST(DomeStars, TheFluxIsTheSameAtEveryDomeSize) {
    // Issue 22 item 3: 512, 1024 and 2048 pixels, at the zenith, half way up and low in the
    // south-west: the discrete normalization makes each exact (float sums: 1e-5).
    for (const glm::dvec3& d : {domeDirection(90, 0), domeDirection(47.3, 20.0), domeDirection(12.0, -135.0)})
        for (const int size : {512, 1024, 2048}) {
            const DomeStar s = drawOnDome(size, d);
            EXPECT_NEAR(s.flux, s.expected, 1e-5 * s.expected) << size << " px, elevation " << std::asin(d.y) / k_degree;
        }
}

TEST(DomeStars, TheFluxIsStableAsTheStarDriftsBySubPixelSteps) {
    // Twenty steps of a tenth of a pixel (π/1024 rad per pixel at the centre of a 1024 dome),
    // along a diagonal away from the zenith: within 1e-5 of the flux in every frame, so within
    // far less than the issue's 1% from frame to frame.
    const double pixel = k_pi / 1024.0;
    for (int step = 0; step < 20; ++step) {
        const double e = 60.0 - step * 0.1 * pixel / k_degree, a = 33.0 + step * 0.07 * pixel / k_degree;
        const DomeStar s = drawOnDome(1024, domeDirection(e, a));
        EXPECT_NEAR(s.flux, s.expected, 1e-5 * s.expected) << "step " << step;
    }
}

TEST(DomeStars, AtTheRimOnlyThePartInsideTheCircleIsShown) {
    // A star on the horizon (elevation 0, on the rim of a 180° dome): the normalization counts
    // the footprint past the rim (the mapping continued, fisheye::domeDirectionPastRim), so the
    // frame shows half the flux, not all of it crowded into the half inside. As the star rises,
    // the flux grows smoothly to all of it once the footprint (θ_max) is inside.
    //
    // Which pixels are inside is decided by their centres, a staircase along the rim up to √2/2
    // pixel from the true circle: the core (σ ≥ 0.42 radial pixels at the rim of a 1024 dome,
    // where Δ = √Ω is 0.8 of one) falls one side or the other by where the star sits on it, from
    // Φ(−1.7) to Φ(1.7) of the core (5% to 95%; all of it would be 100%), so single stars vary
    // and the mean over 128 azimuths (the rim's sub-pixel offset spread over a pixel) is half:
    // single shares spread by about 0.3 (Φ of a uniform offset), the mean by 0.3/√128 ≈ 0.027,
    // so within 3 of those, 0.08 (measured: 0.55 over 32 azimuths). Without the sums past the rim
    // every share would be 1.
    const double thetaMax = render::starPsfConstants().haloRadius / k_degree;
    double mean = 0.0;
    constexpr int k_azimuths = 128;
    for (int i = 0; i < k_azimuths; ++i) {
        const DomeStar onRim = drawOnDome(1024, domeDirection(0.0, 10.0 + 80.0 * i / k_azimuths));
        EXPECT_GT(onRim.flux, 0.05 * onRim.expected) << "azimuth step " << i;
        EXPECT_LT(onRim.flux, 0.95 * onRim.expected) << "azimuth step " << i;
        mean += onRim.flux / onRim.expected / k_azimuths;
    }
    EXPECT_NEAR(mean, 0.5, 0.08) << "the mean share shown of a star on the rim";
    double previous = 0.0;
    for (double e = 0.0; e <= thetaMax + 0.5; e += 0.25) {
        const DomeStar s = drawOnDome(1024, domeDirection(e, 70.0));
        EXPECT_GE(s.flux, previous * (1.0 - 1e-5)) << "elevation " << e;
        EXPECT_LE(s.flux, s.expected * (1.0 + 1e-5)) << "elevation " << e;
        previous = s.flux;
    }
    EXPECT_NEAR(previous, drawOnDome(1024, domeDirection(thetaMax + 0.5, 70.0)).expected, 1e-5 * previous);
}
