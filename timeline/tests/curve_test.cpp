// Keyframe curves: exact values at keys, holding outside the key range, no overshoot, continuity,
// constant speed, quaternion arcs, and the numerical extremes of issue [timeline] item 7.
#include "dustdome/timeline/curve.h"
#include "dustdome/timeline/show.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>
#include <glm/geometric.hpp>
#include <glm/gtc/quaternion.hpp>

namespace dustdome::timeline {
namespace {

ScalarCurve scalar(std::vector<std::pair<double, double>> kv, Interpolation mode) {
    std::vector<ScalarCurve::Key> keys;
    for (auto [t, v] : kv) keys.push_back({t, glm::dvec1(v), mode});
    return ScalarCurve(std::move(keys));
}

constexpr Interpolation k_modes[] = {Interpolation::Step,     Interpolation::Linear,
                                     Interpolation::Bezier,   Interpolation::CatmullRom,
                                     Interpolation::EaseIn,   Interpolation::EaseOut,
                                     Interpolation::EaseInOut};

TEST(Curve, ExactValuesAtKeysAndHoldOutside) {
    const std::vector<std::pair<double, double>> kv{
        {0.0, 1.5}, {0.7, -2.25}, {1.3, 8.0}, {4.1, 8.0}, {5.0, 0.1}};
    for (Interpolation mode : k_modes) {
        const ScalarCurve c = scalar(kv, mode);
        for (auto [t, v] : kv) EXPECT_EQ(c.evaluate(t).x, v) << toString(mode) << " t=" << t;
        EXPECT_EQ(c.evaluate(-100.0).x, 1.5) << toString(mode);
        EXPECT_EQ(c.evaluate(1e9).x, 0.1) << toString(mode);
        EXPECT_EQ(c.evaluate(std::nan("")).x, 1.5) << toString(mode);
    }
}

TEST(Curve, SingleKeyIsConstant) {
    const ScalarCurve c = scalar({{2.0, 7.0}}, Interpolation::Bezier);
    EXPECT_TRUE(c.isConstant());
    for (double t : {-1e9, 0.0, 2.0, 3.0, 1e9}) EXPECT_EQ(c.evaluate(t).x, 7.0);
}

TEST(Curve, SegmentShapes) {
    EXPECT_EQ(scalar({{0, 0}, {2, 4}}, Interpolation::Step).evaluate(1.999).x, 0.0);
    EXPECT_DOUBLE_EQ(scalar({{0, 0}, {2, 4}}, Interpolation::Linear).evaluate(0.5).x, 1.0);
    EXPECT_DOUBLE_EQ(scalar({{0, 0}, {2, 4}}, Interpolation::EaseIn).evaluate(1.0).x, 1.0);
    EXPECT_DOUBLE_EQ(scalar({{0, 0}, {2, 4}}, Interpolation::EaseOut).evaluate(1.0).x, 3.0);
    EXPECT_DOUBLE_EQ(scalar({{0, 0}, {2, 4}}, Interpolation::EaseInOut).evaluate(1.0).x, 2.0);
    // Two keys with flat end handles: the smoothstep curve.
    EXPECT_DOUBLE_EQ(scalar({{0, 0}, {2, 4}}, Interpolation::Bezier).evaluate(0.5).x,
                     4.0 * (3 * 0.0625 - 2 * 0.015625));
}

// Auto-clamped Bezier never leaves the range of a segment's two keys on monotone data, and
// stays monotone, for random monotone keys with random spacing.
TEST(Curve, BezierNoOvershootOnMonotoneKeys) {
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> step(0.0, 1.0), gap(1e-3, 3.0);
    for (int trial = 0; trial < 200; ++trial) {
        std::vector<std::pair<double, double>> kv;
        double t = 0, v = 0;
        for (int i = 0; i < 8; ++i) {
            kv.emplace_back(t, v);
            t += gap(rng);
            v += trial % 3 == 0 && i % 2 ? 0.0 : step(rng) * step(rng) * 10;  // flats included
        }
        const ScalarCurve c = scalar(kv, Interpolation::Bezier);
        for (std::size_t i = 0; i + 1 < kv.size(); ++i) {
            double prev = kv[i].second;
            for (int k = 0; k <= 200; ++k) {
                const double tt = kv[i].first + (kv[i + 1].first - kv[i].first) * k / 200.0;
                const double x = c.evaluate(tt).x;
                ASSERT_GE(x, kv[i].second - 1e-12) << "trial " << trial;
                ASSERT_LE(x, kv[i + 1].second + 1e-12) << "trial " << trial;
                ASSERT_GE(x, prev - 1e-12) << "trial " << trial;
                prev = x;
            }
        }
    }
}

TEST(Curve, BezierFlatAtExtremes) {
    const ScalarCurve c = scalar({{0, 0}, {1, 1}, {3, 0}}, Interpolation::Bezier);
    for (int k = 0; k <= 3000; ++k) ASSERT_LE(c.evaluate(k / 1000.0).x, 1.0);
    EXPECT_EQ(c.evaluate(1.0).x, 1.0);
}

// Value and first derivative are continuous across keys (C1) for Bezier and Catmull-Rom.
TEST(Curve, ContinuityAcrossKeys) {
    const std::vector<std::pair<double, double>> kv{{0, 0}, {1, 2}, {1.5, 2.5}, {4, -1}, {5, 3}};
    for (Interpolation mode : {Interpolation::Bezier, Interpolation::CatmullRom}) {
        const ScalarCurve c = scalar(kv, mode);
        for (std::size_t i = 1; i + 1 < kv.size(); ++i) {
            const double t = kv[i].first, h = 1e-6;
            EXPECT_NEAR(c.evaluate(t - h).x, kv[i].second, 1e-4) << toString(mode);
            const double left = (c.evaluate(t).x - c.evaluate(t - h).x) / h;
            const double right = (c.evaluate(t + h).x - c.evaluate(t).x) / h;
            EXPECT_NEAR(left, right, 1e-3 * (1 + std::abs(left))) << toString(mode) << " key " << i;
        }
    }
}

// Keys extremely close in time (1e-12 s apart) give bounded, finite values.
TEST(Curve, NearlyEqualKeyTimes) {
    for (Interpolation mode : k_modes) {
        const ScalarCurve c = scalar({{0, 0}, {1, 5}, {1 + 1e-12, -5}, {2, 0}}, mode);
        for (int k = -10; k <= 2010; ++k) {
            const double x = c.evaluate(k / 1000.0).x;
            ASSERT_TRUE(std::isfinite(x)) << toString(mode);
            if (mode != Interpolation::CatmullRom) {
                ASSERT_LE(std::abs(x), 5.0) << toString(mode);
            }
        }
        EXPECT_EQ(c.evaluate(1 + 1e-12).x, -5.0);
    }
}

TEST(Curve, CatmullRomThroughCollinearEvenKeysIsLinear) {
    std::vector<Vec3Curve::Key> keys;
    for (int i = 0; i < 5; ++i)
        keys.push_back(
            {double(i), glm::dvec3(2.0 * i, -1.0 * i, 0.5 * i), Interpolation::CatmullRom});
    const Vec3Curve c(keys);
    const glm::dvec3 mid = c.evaluate(1.5);
    EXPECT_NEAR(mid.x, 3.0, 1e-12);
    EXPECT_NEAR(mid.y, -1.5, 1e-12);
    EXPECT_NEAR(mid.z, 0.75, 1e-12);
}

TEST(Curve, CatmullRomCoincidentKeysStayFinite) {
    const glm::dvec3 p(1, 2, 3), q(4, 5, 6);
    const Vec3Curve c({{0, p, Interpolation::CatmullRom},
                       {1, p, Interpolation::CatmullRom},
                       {2, q, Interpolation::CatmullRom},
                       {3, q, Interpolation::CatmullRom}});
    for (int k = 0; k <= 300; ++k) {
        const glm::dvec3 v = c.evaluate(k / 100.0);
        ASSERT_TRUE(std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z));
    }
    EXPECT_EQ(c.evaluate(0.5), p);  // a segment between equal keys does not move
}

// Coordinates from 1e-6 to 1e9 pc: interpolation keeps full relative precision.
TEST(Curve, ExtremeCoordinates) {
    for (double scale : {1e-6, 1.0, 1e9}) {
        for (Interpolation mode : k_modes) {
            const Vec3Curve c({{0, glm::dvec3(scale, -scale, 0.5 * scale), mode},
                               {1, glm::dvec3(2 * scale, scale, 0.25 * scale), mode},
                               {2, glm::dvec3(3 * scale, 0, scale), mode}});
            EXPECT_EQ(c.evaluate(1.0), glm::dvec3(2 * scale, scale, 0.25 * scale));
            for (int k = 0; k <= 20; ++k) {
                const glm::dvec3 v = c.evaluate(k / 10.0) / scale;
                ASSERT_LT(glm::length(v), 10.0) << scale;
            }
            if (mode == Interpolation::Linear) {
                EXPECT_NEAR(c.evaluate(0.5).x / scale, 1.5, 1e-15);
            }
        }
    }
}

// The length of the path travelled between t0 and t1 (fine chords, not one chord, so that
// curvature between the two times does not count as slowing down).
double segmentLength(const Vec3Curve& c, double t0, double t1) {
    double len = 0;
    constexpr int n = 200;
    for (int i = 0; i < n; ++i)
        len += glm::length(c.evaluate(t0 + (t1 - t0) * (i + 1) / n) -
                           c.evaluate(t0 + (t1 - t0) * i / n));
    return len;
}

// With constant_speed the point covers equal distances in equal times, whatever the key spacing.
TEST(Curve, ConstantSpeedAlongPath) {
    // A square with unevenly timed corners, linear segments: chords are exact.
    const Vec3Curve square = [] {
        Vec3Curve c({{0, {0, 0, 0}, Interpolation::Linear},
                     {0.2, {1, 0, 0}, Interpolation::Linear},
                     {3.0, {1, 1, 0}, Interpolation::Linear},
                     {3.5, {0, 1, 0}, Interpolation::Linear},
                     {4.0, {0, 0, 0}, Interpolation::Linear}});
        c.setConstantSpeed(nullptr);
        return c;
    }();
    EXPECT_NEAR(square.pathLength(), 4.0, 1e-12);
    for (int k = 0; k < 40; ++k)
        ASSERT_NEAR(segmentLength(square, k * 0.1, k * 0.1 + 0.1), 0.1, 1e-9) << k;

    // A smooth Bezier loop through points of a circle at uneven times: speed constant to 0.1%.
    std::vector<Vec3Curve::Key> keys;
    const double times[] = {0, 0.5, 2.5, 3, 5, 8};
    for (int i = 0; i < 6; ++i)
        keys.push_back({times[i], glm::dvec3(std::cos(i), 0, std::sin(i)) * 100.0});
    Vec3Curve loop(keys);
    loop.setConstantSpeed(nullptr);
    const double expected = loop.pathLength() / 8.0 * 0.05;
    for (int k = 0; k < 160; ++k)
        ASSERT_NEAR(segmentLength(loop, k * 0.05, k * 0.05 + 0.05), expected, 1e-3 * expected);
    EXPECT_EQ(loop.evaluate(0), keys.front().value);
    EXPECT_EQ(loop.evaluate(8), keys.back().value);
}

TEST(Curve, ConstantSpeedWithProgressCurve) {
    const ScalarCurve progress = scalar({{0, 0}, {10, 1}}, Interpolation::EaseInOut);
    Vec3Curve c({{0, {0, 0, 0}, Interpolation::Linear}, {1, {10, 0, 0}, Interpolation::Linear}});
    c.setConstantSpeed(&progress);
    EXPECT_NEAR(c.evaluate(5).x, 5.0, 1e-9);       // half the way at half the progress
    EXPECT_NEAR(c.evaluate(2.5).x, 1.5625, 1e-9);  // smoothstep(0.25) = 0.15625 of 10
    EXPECT_EQ(c.evaluate(10).x, 10.0);
}

TEST(Curve, ZeroLengthPath) {
    Vec3Curve c({{0, {1e9, 1e-6, 3}}, {1, {1e9, 1e-6, 3}}, {2, {1e9, 1e-6, 3}}});
    c.setConstantSpeed(nullptr);
    EXPECT_EQ(c.pathLength(), 0.0);
    for (double t : {-1.0, 0.0, 0.5, 1.7, 9.0}) EXPECT_EQ(c.evaluate(t), glm::dvec3(1e9, 1e-6, 3));
}

glm::dquat axisAngle(double deg, glm::dvec3 axis) {
    return glm::angleAxis(glm::radians(deg), glm::normalize(axis));
}

double angleBetween(const glm::dquat& a, const glm::dquat& b) {
    return glm::degrees(2.0 * std::acos(std::min(1.0, std::abs(glm::dot(a, b)))));
}

TEST(OrientationCurve, SlerpHalfway) {
    const glm::dquat a(1, 0, 0, 0), b = axisAngle(90, {0, 1, 0});
    for (Interpolation mode : {Interpolation::Linear, Interpolation::Bezier}) {
        const OrientationCurve c({{0, a, mode}, {1, b, mode}});
        EXPECT_NEAR(angleBetween(c.evaluate(0.5), axisAngle(45, {0, 1, 0})), 0.0, 1e-6);
        EXPECT_EQ(c.evaluate(0), a);
        EXPECT_NEAR(angleBetween(c.evaluate(1), b), 0.0, 1e-9);
    }
}

TEST(OrientationCurve, ShorterArc) {
    // -b is the same rotation as b; the path must still be the 45-degree one, not 135 degrees.
    const glm::dquat a(1, 0, 0, 0), b = -axisAngle(90, {1, 0, 0});
    const OrientationCurve c({{0, a, Interpolation::Linear}, {1, b, Interpolation::Linear}});
    EXPECT_NEAR(angleBetween(c.evaluate(0.5), axisAngle(45, {1, 0, 0})), 0.0, 1e-6);
}

TEST(OrientationCurve, AntipodalKeysAreOneRotation) {
    const glm::dquat q = axisAngle(30, {1, 2, 3});
    for (Interpolation mode : {Interpolation::Linear, Interpolation::Bezier, Interpolation::Step}) {
        const OrientationCurve c({{0, q, mode}, {1, -q, mode}, {2, q, mode}});
        for (int k = 0; k <= 20; ++k) {
            const glm::dquat r = c.evaluate(k / 10.0);
            ASSERT_TRUE(std::isfinite(r.w));
            ASSERT_NEAR(angleBetween(r, q), 0.0, 1e-6);
        }
    }
}

TEST(OrientationCurve, HalfTurnApartAndSquadThroughKeys) {
    const glm::dquat a(1, 0, 0, 0), b = axisAngle(180, {0, 0, 1}), c3 = axisAngle(90, {1, 0, 0});
    const OrientationCurve c({{0, a}, {1, b}, {2.5, c3}, {3, a}});
    EXPECT_NEAR(angleBetween(c.evaluate(1), b), 0.0, 1e-9);
    EXPECT_NEAR(angleBetween(c.evaluate(2.5), c3), 0.0, 1e-9);
    for (int k = 0; k <= 300; ++k) {
        const glm::dquat r = c.evaluate(k / 100.0);
        ASSERT_NEAR(glm::length(r), 1.0, 1e-12);
        if (k > 0) {  // continuous
            ASSERT_LT(angleBetween(r, c.evaluate((k - 1) / 100.0)), 10.0);
        }
    }
}

TEST(OrientationCurve, LogExpRoundTrip) {
    const glm::dquat q = axisAngle(73, {0.3, -1, 0.2});
    const glm::dquat r = quatExp(quatLog(q));
    for (int c = 0; c < 4; ++c) EXPECT_NEAR(q[c], r[c], 1e-15);
    EXPECT_EQ(quatExp(glm::dquat(0, 0, 0, 0)), glm::dquat(1, 0, 0, 0));
}

glm::dvec3 forwardOf(const glm::dquat& q) {
    return q * glm::dvec3(0, 0, -1);
}
glm::dvec3 upOf(const glm::dquat& q) {
    return q * glm::dvec3(0, 1, 0);
}

TEST(LookAt, LooksAtTheTarget) {
    const glm::dquat id = lookAtOrientation({0, 0, 0}, {0, 0, -5}, {0, 1, 0}, {});
    EXPECT_NEAR(angleBetween(id, glm::dquat(1, 0, 0, 0)), 0.0, 1e-9);
    const glm::dquat q = lookAtOrientation({1, 2, 3}, {4, 2, 3}, {0, 1, 0}, {});
    EXPECT_NEAR(glm::distance(forwardOf(q), glm::dvec3(1, 0, 0)), 0.0, 1e-12);
    EXPECT_NEAR(glm::distance(upOf(q), glm::dvec3(0, 1, 0)), 0.0, 1e-12);
    // +X is right: looking along world +X with +Y up, right is world +Z.
    EXPECT_NEAR(glm::distance(q * glm::dvec3(1, 0, 0), glm::dvec3(0, 0, 1)), 0.0, 1e-12);
}

TEST(LookAt, TargetAtCameraUsesFallback) {
    const glm::dvec3 p(1e9, -1e9, 1e9);
    const glm::dquat q = lookAtOrientation(p, p, {0, 1, 0}, {0, 0, 3});
    EXPECT_NEAR(glm::distance(forwardOf(q), glm::dvec3(0, 0, 1)), 0.0, 1e-12);
    const glm::dquat r = lookAtOrientation(p, p, {0, 1, 0}, {0, 0, 0});
    EXPECT_NEAR(glm::distance(forwardOf(r), glm::dvec3(0, 0, -1)), 0.0, 1e-12);
    const glm::dquat s = lookAtOrientation({0, 0, 0}, {0, 0, 0}, {0, 1, 0}, {});
    EXPECT_NEAR(glm::length(s), 1.0, 1e-12);
}

TEST(LookAt, UpAlongViewDirection) {
    for (glm::dvec3 dir : {glm::dvec3(0, 1, 0), glm::dvec3(0, -1, 0), glm::dvec3(0, 0, 1)}) {
        const glm::dquat q = lookAtOrientation({0, 0, 0}, dir * 1e-6, dir, {});
        EXPECT_NEAR(glm::distance(forwardOf(q), dir), 0.0, 1e-12);
        EXPECT_NEAR(glm::dot(upOf(q), dir), 0.0, 1e-12);
        EXPECT_NEAR(glm::length(q), 1.0, 1e-12);
    }
}

TEST(LookAt, TinyOffsetsAtLargeCoordinates) {
    // 1 pc offset at 1e9 pc is still a well-defined direction.
    const glm::dquat q = lookAtOrientation({1e9, 0, 0}, {1e9, 0, -1}, {0, 1, 0}, {});
    EXPECT_NEAR(angleBetween(q, glm::dquat(1, 0, 0, 0)), 0.0, 1e-6);
}

}  // namespace
}  // namespace dustdome::timeline
