// Extremes: the timeline (issue 10 item 4): extreme times, one key, huge frame numbers, keys far
// apart and close together; monotone keys interpolate without leaving their range in every mode.
// (timeline/tests covers each mode's shape, Bezier overshoot and near-equal key times; these sweep
// every mode and the limits of time and frame numbers.)
#include "dustdome/scene/scene_json.h"
#include "dustdome/timeline/curve.h"
#include "dustdome/timeline/show.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

using namespace dustdome;
using namespace dustdome::timeline;

namespace {
const double k_inf = std::numeric_limits<double>::infinity();
}

TEST(ExtremesTimeline, OneKeyHoldsAtEveryTime) {
    for (const InterpolationName& mode : interpolationNames()) {
        const Curve<1> c({{.t = 3.0, .value = glm::dvec1(7.5), .interp = mode.mode}});
        for (double t : {-k_inf, -1e300, -1.0, 3.0, 1e15, 1e300, k_inf, std::numeric_limits<double>::denorm_min()})
            EXPECT_EQ(c.evaluate(t).x, 7.5) << mode.name << " t=" << t;
    }
}

TEST(ExtremesTimeline, MonotoneKeysStayInRangeInEveryModeAtAnyScale) {
    // Values rising with time, keys at uneven spacing, at time scales from 1e-9 s to 1e12 s: every
    // interpolated value lies between its segment's keys' values (hence in the keys' range), and
    // the curve never goes down. Catmull-Rom may not promise monotonicity between keys, so for it
    // only the range of all keys is required.
    const double values[] = {0.0, 0.1, 5.0, 5.0, 5.5, 100.0};
    const double times[] = {0.0, 1.0, 1.3, 4.0, 4.001, 9.0};
    for (const InterpolationName& mode : interpolationNames())
        for (double scale : {1e-9, 1.0, 1e12}) {
            std::vector<Curve<1>::Key> keys;
            for (int i = 0; i < 6; ++i) keys.push_back({.t = -5.0 * scale + times[i] * scale, .value = glm::dvec1(values[i]), .interp = mode.mode});
            const Curve<1> c(keys);
            double previous = -k_inf;
            for (int i = 0; i <= 9000; ++i) {
                const double t = -5.0 * scale + 9.0 * scale * i / 9000.0;
                const double v = c.evaluate(t).x;
                ASSERT_TRUE(std::isfinite(v)) << mode.name << " t=" << t;
                ASSERT_GE(v, 0.0) << mode.name << " scale " << scale << " t=" << t;
                ASSERT_LE(v, 100.0) << mode.name << " scale " << scale << " t=" << t;
                if (mode.mode != Interpolation::CatmullRom) {
                    ASSERT_GE(v, previous - 1e-9) << mode.name << " scale " << scale << " t=" << t;
                }
                previous = v;
            }
            EXPECT_EQ(c.evaluate(-k_inf).x, 0.0);
            EXPECT_EQ(c.evaluate(k_inf).x, 100.0);
        }
}

TEST(ExtremesTimeline, FarApartKeysAndHugeCoordinatesStayFinite) {
    // Keys at ±1e15 s with values at ±1e150 (squared distances, which Catmull-Rom's centripetal
    // parametrisation forms, stay below DBL_MAX): finite everywhere, in every mode.
    for (const InterpolationName& mode : interpolationNames()) {
        const Curve<3> c({{.t = -1e15, .value = glm::dvec3(-1e150, 0, 1), .interp = mode.mode},
                          {.t = 1e15, .value = glm::dvec3(1e150, 1e-300, 1), .interp = mode.mode}});
        for (double t : {-1e15, -1.0, 0.0, 1.0, 1e15}) {
            const glm::dvec3 v = c.evaluate(t);
            EXPECT_TRUE(std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z)) << mode.name << " t=" << t;
            EXPECT_EQ(v.z, 1.0) << mode.name;
        }
    }
}

TEST(ExtremesTimeline, HugeFrameNumbersEvaluateToTheHeldEndOfTheShow) {
    // Frames far outside a show's range (±2^53, beyond any real show, and INT64 extremes) give
    // the held first or last state: finite, with no NaN or Inf anywhere in the state.
    const Show show = Show::load("shows/default.yaml");
    for (std::int64_t frame : {std::int64_t(1) << 53, std::numeric_limits<std::int64_t>::max(), -(std::int64_t(1) << 53),
                               std::numeric_limits<std::int64_t>::min()}) {
        const scene::SceneState s = show.evaluateFrame(frame);
        const std::string json = scene::toJson(s);
        EXPECT_EQ(json.find("nan"), std::string::npos) << frame;
        EXPECT_EQ(json.find("inf"), std::string::npos) << frame;
        EXPECT_TRUE(std::isfinite(s.camera.position.x) && std::isfinite(s.camera.position.y) && std::isfinite(s.camera.position.z));
        EXPECT_TRUE(std::isfinite(s.time.seconds)) << frame;
        EXPECT_EQ(s.time.frame, frame);
        // Everything but the frame's own time and number equals the held end (a million frames
        // past the show's ends, beyond its last key).
        scene::SceneState end = show.evaluateFrame(frame > 0 ? show.lastFrame() + 1000000 : show.firstFrame() - 1000000);
        end.time = s.time;
        EXPECT_EQ(json, scene::toJson(end)) << frame;
    }
}
