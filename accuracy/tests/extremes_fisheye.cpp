// Extremes: the fisheye (issue 10 item 4): the rim, the centre, 360°, vanishing fields of view,
// tilts at ±90°, one-pixel frames; every value finite, and a uniform sky resampled exactly.
// (fisheye/tests checks the conventions at cardinal points, NaN texels and the seams; these sweep
// the spec's limits and just beyond them.)
#include "dustdome/fisheye/resample.h"
#include "dustdome/testing/error_of.h"

#include <gtest/gtest.h>

#include <glm/geometric.hpp>

#include <cmath>
#include <limits>

using namespace dustdome;
using namespace dustdome::fisheye;

namespace {
const double k_fovs[] = {1e-6, 1.0, 90.0, 180.0, 270.0, 359.999, 360.0};
const double k_tilts[] = {-90.0, -45.0, 0.0, 89.999, 90.0};
}  // namespace

TEST(ExtremesFisheye, MappingIsFiniteAtTheRimCentreAndCorners) {
    for (double fov : k_fovs)
        for (double tilt : k_tilts)
            for (int size : {1, 2, 3, 1024}) {
                const DomemasterSpec spec{.size = size, .fovDegrees = fov, .tiltDegrees = tilt};
                ASSERT_EQ(dustdome::testing::errorOf([&] { spec.validate(); }), "(no error)");
                const double s = size;
                // The centre is the zenith; exact edges, corners and the rim points.
                const auto centre = imageToDome(spec, {s / 2, s / 2});
                ASSERT_TRUE(centre.has_value());
                EXPECT_NEAR(glm::length(*centre - glm::dvec3(0, 1, 0)), 0.0, 1e-12);
                for (const glm::dvec2 p : {glm::dvec2{0, 0}, glm::dvec2{s, s}, glm::dvec2{0, s / 2}, glm::dvec2{s, s / 2},
                                           glm::dvec2{s / 2, 0}, glm::dvec2{s / 2, s}, glm::dvec2{s / 2, s * (1 - 1e-15)},
                                           glm::dvec2{-1e300, 5}, glm::dvec2{1e300, 1e300}}) {
                    const auto d = imageToDome(spec, p);
                    if (d) {
                        EXPECT_TRUE(std::isfinite(d->x) && std::isfinite(d->y) && std::isfinite(d->z));
                        EXPECT_NEAR(glm::length(*d), 1.0, 1e-12) << fov << " " << tilt << " " << p.x << "," << p.y;
                    }
                    const double a = rimAlpha(spec, p);
                    EXPECT_TRUE(a >= 0.0 && a <= 1.0) << a;
                }
                // Every axis direction maps inside the frame or nowhere, never to NaN.
                for (const glm::dvec3 d : {glm::dvec3{0, 1, 0}, glm::dvec3{0, -1, 0}, glm::dvec3{1, 0, 0}, glm::dvec3{-1, 0, 0},
                                           glm::dvec3{0, 0, 1}, glm::dvec3{0, 0, -1}, glm::dvec3{1e-300, -1, 0}}) {
                    const auto p = domeToImage(spec, d);
                    if (p) {
                        EXPECT_TRUE(p->x >= 0.0 && p->x <= s && p->y >= 0.0 && p->y <= s) << fov << " " << p->x << "," << p->y;
                    }
                }
            }
}

TEST(ExtremesFisheye, UniformSkyResamplesExactlyAtEveryLimit) {
    // A cube of constant radiance 0.5 is the same sky whatever the mapping: every covered pixel is
    // 0.5 · alpha (premultiplied), alpha in [0, 1], exactly up to float rounding.
    CubeMap cube(8, {"R", "G", "B"});
    for (auto& face : cube.faces)
        for (float& v : face.pixels) v = 0.5f;
    for (double fov : k_fovs)
        for (double tilt : k_tilts)
            for (int size : {1, 3, 16}) {
                const DomemasterSpec spec{.size = size, .fovDegrees = fov, .tiltDegrees = tilt, .rimFeather = size > 3 ? 1.5 : 0.0};
                const image::Image img = resampleToDomemaster(cube, spec, {.supersample = 3});
                ASSERT_EQ(img.width, size);
                for (int y = 0; y < size; ++y)
                    for (int x = 0; x < size; ++x) {
                        const float a = img.at(x, y, 3);
                        ASSERT_TRUE(a >= 0.0f && a <= 1.0f) << fov << " " << tilt;
                        for (std::size_t c = 0; c < 3; ++c)
                            ASSERT_NEAR(img.at(x, y, c), 0.5f * a, 1e-6f) << fov << " " << tilt << " " << size << " " << x << "," << y;
                    }
            }
}

TEST(ExtremesFisheye, FullResolutionFaceSizeDoesNotOverflowForTinyFields) {
    // Regression test (a bug this suite found, since fixed): validate() accepts any FOV in (0, 360], but
    // fullResolutionFaceSize (fisheye/src/domemaster.cpp:80) converts 2·size/FOV to int
    // unchecked; at FOV 1e-6° and 1024 pixels that is 1.2e11, out of int's range (undefined
    // behaviour; x86 gives INT_MIN). The face size must stay positive (clamped, or refused).
    for (double fov : k_fovs)
        for (int size : {1, 1024, 8192}) {
            const DomemasterSpec spec{.size = size, .fovDegrees = fov};
            EXPECT_GE(fullResolutionFaceSize(spec), 1) << fov << " " << size;
        }
}

TEST(ExtremesFisheye, SpecsJustBeyondTheLimitsAreRefused) {
    const double nan = std::nan(""), inf = std::numeric_limits<double>::infinity();
    for (const DomemasterSpec spec : {DomemasterSpec{.size = 0}, DomemasterSpec{.size = -1},
                                      DomemasterSpec{.fovDegrees = 0.0}, DomemasterSpec{.fovDegrees = std::nextafter(360.0, 400.0)},
                                      DomemasterSpec{.fovDegrees = nan}, DomemasterSpec{.fovDegrees = inf},
                                      DomemasterSpec{.tiltDegrees = std::nextafter(90.0, 100.0)}, DomemasterSpec{.tiltDegrees = -90.0001},
                                      DomemasterSpec{.tiltDegrees = nan}, DomemasterSpec{.rimFeather = -1e-300},
                                      DomemasterSpec{.rimFeather = nan}})
        EXPECT_NE(dustdome::testing::errorOf([&] { spec.validate(); }), "(no error)")
            << spec.size << " " << spec.fovDegrees << " " << spec.tiltDegrees << " " << spec.rimFeather;
}
