#include "dustdome/base/error.h"
#include "dustdome/fisheye/domemaster.h"
#include "dustdome/fisheye/guides.h"

#include <gtest/gtest.h>

#include <glm/geometric.hpp>

#include <cmath>
#include <numbers>
#include <random>

using namespace dustdome;
using namespace dustdome::fisheye;

namespace {
constexpr double k_pi = std::numbers::pi;
void expectDir(std::optional<glm::dvec3> got, glm::dvec3 want, const char* what) {
    ASSERT_TRUE(got) << what;
    EXPECT_NEAR(got->x, want.x, 1e-12) << what;
    EXPECT_NEAR(got->y, want.y, 1e-12) << what;
    EXPECT_NEAR(got->z, want.z, 1e-12) << what;
}
}  // namespace

TEST(Domemaster, ConventionsAtTheCardinalPoints) {
    const DomemasterSpec spec{.size = 1024};
    const double n = spec.size;
    expectDir(imageToDome(spec, {n / 2, n / 2}), {0, 1, 0}, "centre: zenith");
    expectDir(imageToDome(spec, {n / 2, n}), {0, 0, -1}, "bottom edge: the front horizon");
    expectDir(imageToDome(spec, {n / 2, 0}), {0, 0, 1}, "top edge: the back horizon");
    expectDir(imageToDome(spec, {n, n / 2}), {1, 0, 0}, "right edge: the viewer's right");
    expectDir(imageToDome(spec, {0, n / 2}), {-1, 0, 0}, "left edge: the viewer's left");
    // Equidistant: halfway to the edge is 45° elevation.
    expectDir(imageToDome(spec, {n / 2, 0.75 * n}), {0, std::sqrt(0.5), -std::sqrt(0.5)}, "45° front");
    EXPECT_FALSE(imageToDome(spec, {0, 0})) << "corners lie outside the circle";
    EXPECT_FALSE(imageToDome(spec, {n / 2, n + 1e-9}));
}

TEST(Domemaster, Fov360PutsTheNadirOnTheRim) {
    const DomemasterSpec spec{.size = 512, .fovDegrees = 360};
    expectDir(imageToDome(spec, {256, 512}), {0, -1, 0}, "rim: nadir");
    expectDir(imageToDome(spec, {256, 384}), {0, 0, -1}, "half radius: front horizon");
    const auto p = domeToImage(spec, {0, -1, 0});
    ASSERT_TRUE(p);
    EXPECT_NEAR(p->y, 512, 1e-9);
}

TEST(Domemaster, RoundTripIsExact) {
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> uni(0.0, 1.0);
    for (double fov : {90.0, 180.0, 210.0, 300.0}) {
        const DomemasterSpec spec{.size = 2048, .fovDegrees = fov};
        for (int i = 0; i < 2000; ++i) {
            const glm::dvec2 p(uni(rng) * 2048, uni(rng) * 2048);
            const auto d = imageToDome(spec, p);
            if (!d) continue;
            EXPECT_NEAR(glm::length(*d), 1.0, 1e-12);
            const auto q = domeToImage(spec, *d);
            ASSERT_TRUE(q) << fov;
            EXPECT_NEAR(q->x, p.x, 1e-8) << fov;
            EXPECT_NEAR(q->y, p.y, 1e-8) << fov;
        }
    }
    EXPECT_FALSE(domeToImage(DomemasterSpec{}, {0, -1, 0})) << "below the horizon of a 180° dome";
    EXPECT_FALSE(domeToImage(DomemasterSpec{}, {0, 0, 0}));
}

TEST(Domemaster, TiltPutsTheCameraForwardAtThatElevation) {
    for (double tilt : {0.0, 21.0, 30.0, 55.0}) {
        const DomemasterSpec spec{.size = 1000, .tiltDegrees = tilt};
        const glm::dvec3 forward = domeFromCamera(spec) * glm::dvec3(0, 0, -1);
        EXPECT_NEAR(std::asin(forward.y) * 180 / k_pi, tilt, 1e-12);
        const auto p = domeToImage(spec, forward);
        ASSERT_TRUE(p);
        EXPECT_NEAR(p->x, 500, 1e-9) << "on the front meridian";
        EXPECT_NEAR(p->y, 500 + 500 * (90 - tilt) / 90, 1e-9) << tilt;
        // Camera right stays the viewer's right; camera up tips backward.
        const glm::dvec3 right = domeFromCamera(spec) * glm::dvec3(1, 0, 0);
        EXPECT_NEAR(right.x, 1, 1e-15);
        const glm::dvec3 up = domeFromCamera(spec) * glm::dvec3(0, 1, 0);
        EXPECT_GE(up.z, 0);
    }
}

TEST(Domemaster, FaceSizeForFullResolution) {
    // DESIGN.md: W ≥ 2N/π, about 2608 for a 4K master.
    EXPECT_EQ(fullResolutionFaceSize({.size = 4096}), 2608);
    EXPECT_EQ(fullResolutionFaceSize({.size = 1024}), 652);
    EXPECT_EQ(fullResolutionFaceSize({.size = 1024, .fovDegrees = 360}), 326);
}

TEST(Domemaster, RimAlphaAndFeather) {
    DomemasterSpec spec{.size = 100};
    EXPECT_EQ(rimAlpha(spec, {50, 50}), 1.0);
    EXPECT_EQ(rimAlpha(spec, {50, 0.5}), 1.0);
    EXPECT_EQ(rimAlpha(spec, {1, 1}), 0.0);
    spec.rimFeather = 4;
    EXPECT_EQ(rimAlpha(spec, {50, 0}), 0.0);
    EXPECT_NEAR(rimAlpha(spec, {50, 2}), 0.5, 1e-12);  // halfway through the feather
    EXPECT_EQ(rimAlpha(spec, {50, 4}), 1.0);
}

TEST(Domemaster, ValidateNamesTheField) {
    auto message = [](DomemasterSpec s) {
        try {
            s.validate();
        } catch (const Error& e) {
            return std::string(e.what());
        }
        return std::string();
    };
    EXPECT_EQ(message({.size = 0}), "dome.size must be positive (got 0)");
    EXPECT_EQ(message({.fovDegrees = 400}), "dome.fov must be in (0, 360] degrees (got 400.000000)");
    EXPECT_EQ(message({.tiltDegrees = 95}), "dome.tilt must be in [-90, 90] degrees (got 95.000000)");
    EXPECT_EQ(message({}), "");
}

TEST(DomeGuides, CirclesEveryFifteenDegreesTheFrontAndTheCameraForward) {
    // Issue 20 item 8. On a black 512² 180° master with tilt 30: the equidistant mapping puts
    // elevation a at r = (90 − a)/90 · 256 pixels from the centre, so along the row through
    // the centre, to the right, the lit pixels are those circles (and the spring line at the
    // rim), and nothing lies between them.
    const DomemasterSpec spec{.size = 512, .fovDegrees = 180, .tiltDegrees = 30};
    image::Image img(512, 512, {"R", "G", "B"});
    drawDomeGuides(img, spec);
    const int y = 255;  // centre 255.5: half a pixel below the circle centre at 256
    for (int a = 75; a >= 15; a -= 15) {
        const double r = (90.0 - a) / 90.0 * 256.0;
        float peak = 0;
        for (int x = int(256 + r) - 1; x <= int(256 + r) + 1; ++x) peak = std::max(peak, img.at(x, y, 0));
        EXPECT_GE(peak, 0.2f) << "the " << a << "° circle at r = " << r;
        const double between = (90.0 - (a - 7.5)) / 90.0 * 256.0;  // halfway to the next one
        EXPECT_EQ(img.at(int(256 + between), y, 0), 0.0f) << "nothing between circles";
    }
    EXPECT_GE(img.at(256, 0, 1), 0.79f) << "the spring line at the top (back) of the rim";
    // The front meridian: from the centre down to the front (bottom), not up to the back.
    for (int row : {300, 350, 400, 480}) EXPECT_GE(std::max(img.at(255, row, 0), img.at(256, row, 0)), 0.45f) << row;
    EXPECT_EQ(img.at(256, 100, 0), 0.0f);
    // The camera's forward direction at elevation 30: r = 60/90 · 256 = 170.7 below the centre,
    // a cross whose arm reaches 4 pixels to the side.
    EXPECT_GE(img.at(256 + 3, int(256 + 170.67), 0), 0.79f);
    // Compass letters just inside the rim: R on the right, L on the left.
    auto litIn = [&](int x0, int x1, int y0, int y1) {
        float m = 0;
        for (int yy = y0; yy < y1; ++yy)
            for (int xx = x0; xx < x1; ++xx) m = std::max(m, img.at(xx, yy, 0));
        return m;
    };
    EXPECT_GE(litIn(490, 506, 250, 262), 0.79f);
    EXPECT_GE(litIn(6, 22, 250, 262), 0.79f);
    // A line never darkens the picture.
    image::Image white(512, 512, {"R", "G", "B"});
    for (float& v : white.pixels) v = 1.0f;
    drawDomeGuides(white, spec);
    for (const float v : white.pixels) ASSERT_EQ(v, 1.0f);
}
