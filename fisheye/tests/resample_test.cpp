#include "dustdome/fisheye/resample.h"

#include "test_cubes.h"

#include <gtest/gtest.h>

#include <glm/geometric.hpp>

#include <cmath>
#include <numbers>
#include <random>

using namespace dustdome;
using namespace dustdome::fisheye;

namespace {
constexpr double k_pi = std::numbers::pi;

using dustdome::fisheye::testing::cubeOf;
}  // namespace

TEST(Cube, FaceRoundTripAndGlConventions) {
    // GL Table 8.19 spot checks: +x face centre, and where +y and -z sit on it.
    EXPECT_EQ(directionToFace({1, 0, 0}).face, CubeFace::PosX);
    EXPECT_EQ(directionToFace({0, 1, 0}).face, CubeFace::PosY);
    EXPECT_EQ(directionToFace({0, 0, -1}).face, CubeFace::NegZ);
    const FacePoint p = directionToFace({1, 0.5, -0.5});  // up and toward -z on +x
    EXPECT_EQ(p.face, CubeFace::PosX);
    EXPECT_DOUBLE_EQ(p.st.x, 0.75);  // s_c = -r_z
    EXPECT_DOUBLE_EQ(p.st.y, 0.25);  // t_c = -r_y: up is toward row 0
    std::mt19937 rng(3);
    std::normal_distribution<double> g;
    for (int i = 0; i < 5000; ++i) {
        const glm::dvec3 d = glm::normalize(glm::dvec3(g(rng), g(rng), g(rng)));
        const FacePoint q = directionToFace(d);
        const glm::dvec3 back = glm::normalize(faceToDirection(q.face, q.st));
        ASSERT_NEAR(glm::length(back - d), 0.0, 1e-12);
    }
}

TEST(Cube, NeededRectsFor180And360) {
    const int w = 256;
    const auto r180 = neededFaceRects(180, w);
    EXPECT_EQ(r180[int(CubeFace::PosY)].pixels(), w * w) << "the top face is needed whole";
    EXPECT_TRUE(r180[int(CubeFace::NegY)].empty()) << "a 180° dome never sees the bottom face";
    for (CubeFace f : {CubeFace::PosX, CubeFace::NegX, CubeFace::PosZ, CubeFace::NegZ}) {
        const FaceRect& r = r180[int(f)];
        EXPECT_EQ(r.x0, 0);
        EXPECT_EQ(r.x1, w);
        EXPECT_EQ(r.y0, 0);
        // The upper half, plus the filtering margin of a few texels.
        EXPECT_GE(r.y1, w / 2);
        EXPECT_LE(r.y1, w / 2 + 4) << cubeFaceName(f);
    }
    for (const FaceRect& r : neededFaceRects(360, w)) EXPECT_EQ(r.pixels(), w * w);
    const auto r90 = neededFaceRects(90, w);  // θ ≤ 45°: the top face only, not quite whole
    // θ ≤ 45°: the cap touches the top face's edge midpoints, so its bounding box is the whole
    // top face, and only a sliver along the top edge of each side face.
    EXPECT_EQ(r90[int(CubeFace::PosY)].pixels(), w * w);
    EXPECT_FALSE(r90[int(CubeFace::PosX)].empty()) << "the side faces' top edges are at θ = 45°";
    EXPECT_LE(r90[int(CubeFace::PosX)].y1, 4);
    EXPECT_TRUE(r90[int(CubeFace::NegY)].empty());
}

TEST(Cube, EverySampleOfTheDomeFallsInANeededRect) {
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> uni(0.0, 1.0);
    const int w = 200;
    for (double fov : {120.0, 180.0, 230.0}) {
        const auto rects = neededFaceRects(fov, w);
        const DomemasterSpec spec{.size = 1000, .fovDegrees = fov};
        for (int i = 0; i < 20000; ++i) {
            const auto d = imageToDome(spec, {uni(rng) * 1000, uni(rng) * 1000});
            if (!d) continue;
            const FacePoint p = directionToFace(*d);
            const FaceRect& r = rects[std::size_t(p.face)];
            // The bilinear footprint: texels floor(st*w - 0.5) and the next one.
            const int x0 = int(std::floor(p.st.x * w - 0.5)), y0 = int(std::floor(p.st.y * w - 0.5));
            ASSERT_GE(std::max(x0, 0), r.x0) << fov;
            ASSERT_GE(std::max(y0, 0), r.y0) << fov;
            ASSERT_LE(std::min(x0 + 2, w), r.x1) << fov;
            ASSERT_LE(std::min(y0 + 2, w), r.y1) << fov;
        }
    }
}

TEST(Resample, DirectionCubeResamplesToTheAnalyticFisheye) {
    // Texels encode their own direction; the resampled colour, normalized, must be the analytic
    // direction of each pixel within a fraction of a pixel.
    const DomemasterSpec spec{.size = 256};
    const int w = fullResolutionFaceSize(spec);
    const CubeMap cube = cubeOf(w, [](glm::dvec3 d) { return d; });
    const image::Image img = resampleToDomemaster(cube, spec, {.supersample = 1});
    const double pixelAngle = spec.fovDegrees * k_pi / 180.0 / spec.size;
    double worst = 0, worstSeam = 0;
    for (int y = 0; y < spec.size; ++y)
        for (int x = 0; x < spec.size; ++x) {
            const auto d = imageToDome(spec, {x + 0.5, y + 0.5});
            if (!d) continue;
            const glm::dvec3 got(img.at(x, y, 0), img.at(x, y, 1), img.at(x, y, 2));
            const double angle = std::acos(std::clamp(glm::dot(glm::normalize(got), *d), -1.0, 1.0));
            // Within half a texel of an edge the bilinear footprint spans two faces folded at 90°,
            // and weights computed in one face's plane misplace the other face's texel; toward
            // the cube corners this reaches about 0.12 texel (measured; GL's seamless cube-map
            // filtering, §8.13.1, makes the same choice). Inside a face only the second-order
            // bilinear error remains.
            const FacePoint p = directionToFace(*d);
            const bool seam = std::min({p.st.x, p.st.y, 1 - p.st.x, 1 - p.st.y}) * w < 0.5;
            double& bucket = seam ? worstSeam : worst;
            bucket = std::max(bucket, angle / pixelAngle);
        }
    EXPECT_LT(worst, 0.01) << "worst angular error inside faces, in pixels";
    EXPECT_LT(worstSeam, 0.15) << "worst angular error along face seams, in pixels";
}

TEST(Resample, NoStepAcrossFaceSeams) {
    // A smooth function of direction. Bilinear interpolation errs by O(h²) inside a face; a seam
    // handled by clamping instead of reading the neighbouring face would err by O(h), the
    // gradient times half a texel. Compare errors next to seams with errors inside faces.
    auto f = [](glm::dvec3 d) {
        const double v = 0.5 + 0.3 * d.x + 0.2 * d.z + 0.4 * d.x * d.z + 0.1 * d.y;
        return glm::dvec3(v, 1 - v, 0.25 * v);
    };
    const int w = 64;
    const CubeMap cube = cubeOf(w, f);
    std::mt19937 rng(5);
    std::normal_distribution<double> g;
    double seamWorst = 0, interiorWorst = 0;
    for (int i = 0; i < 200000; ++i) {
        const glm::dvec3 d = glm::normalize(glm::dvec3(g(rng), g(rng), g(rng)));
        float out[3];
        cube.sample(d, out);
        const double err = std::abs(double(out[0]) - f(d).x);
        const FacePoint p = directionToFace(d);
        const double edge = std::min({p.st.x, p.st.y, 1 - p.st.x, 1 - p.st.y}) * w;  // in texels
        (edge < 0.5 ? seamWorst : interiorWorst) = std::max(edge < 0.5 ? seamWorst : interiorWorst, err);
    }
    const double texel = 2.0 / w;  // angular size of a texel at a face centre, radians
    EXPECT_LT(interiorWorst, texel * texel);
    EXPECT_LT(seamWorst, 2 * texel * texel) << "interior " << interiorWorst;
}

TEST(Resample, AlphaAndFiniteValuesAtRimAndCentre) {
    const DomemasterSpec spec{.size = 64, .rimFeather = 2};
    const CubeMap cube = cubeOf(32, [](glm::dvec3 d) { return glm::dvec3(1.0, d.y, 0.5); });
    const image::Image img = resampleToDomemaster(cube, spec, {.supersample = 4});
    for (float v : img.pixels) ASSERT_TRUE(std::isfinite(v));
    EXPECT_EQ(img.at(0, 0, 3), 0.0f) << "corner: outside the circle";
    EXPECT_EQ(img.at(0, 0, 0), 0.0f) << "black outside the circle";
    EXPECT_FLOAT_EQ(img.at(32, 32, 3), 1.0f);
    // The centre pixel averages d.y over texels within 1.5 texels of the zenith on a 32-texel
    // face: angles up to α = atan(1.5 · 2/32 · √2) ≈ 0.13 rad, so d.y ≥ cos α ≈ 0.991.
    EXPECT_NEAR(img.at(32, 32, 1), 1.0f, 0.01f) << "centre: the zenith";
    const float rim = img.at(32, 0, 3);  // the top-centre pixel straddles the feathered rim
    EXPECT_GT(rim, 0.0f);
    EXPECT_LT(rim, 1.0f);
    EXPECT_NEAR(img.at(32, 0, 0), rim, 1e-6) << "premultiplied: R = 1 · alpha";
}
