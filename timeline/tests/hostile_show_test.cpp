// Hostile and clumsy show files that the fixtures of data/bad cannot hold (issue 18): documents
// generated at sizes that hung or exhausted memory, values at the edges of double, and the
// look-at frame at the limits the schema now sets. Each failed before the fix (a hang, an abort
// in OrientationCurve, a wrong message) and gives its exact result now.
#include "dustdome/timeline/show.h"

#include "dustdome/testing/error_of.h"

#include <glm/geometric.hpp>
#include <glm/gtc/quaternion.hpp>

#include <cmath>
#include <string>

#include <gtest/gtest.h>

namespace dustdome::timeline {
namespace {

using dustdome::testing::errorOf;

Show parse(const std::string& text) {
    return Show::parse(text, "h.yaml", ".");
}

TEST(HostileShow, HundredThousandNestedBracketsAreRefusedAtTheDepthLimit) {
    // libyaml's time grew with the square of the depth: 25-50 s for 10^5 levels.
    const std::string text = "show: {name: deep, duration: 1}\nx: " + std::string(100000, '[') +
                             std::string(100000, ']') + "\n";
    EXPECT_EQ(errorOf([&] { parse(text); }),
              "h.yaml:2:259: error: lists and maps nest deeper than 256 levels");
}

TEST(HostileShow, AliasesThatExpandWithoutBoundAreRefused) {
    // "Billion laughs": each level names the one below ten times; nine levels stand for 10^9
    // nodes in a file of 1 KB, which the parser would have walked through the stars. The same
    // limit bounds a large document without aliases (measure_hostile.sh).
    std::string text =
        "show: {name: laughs, duration: 1}\na0: &a0 [x, x, x, x, x, x, x, x, x, x]\n";
    for (int i = 1; i < 9; ++i) {
        const std::string p = "*a" + std::to_string(i - 1);
        text += "a" + std::to_string(i) + ": &a" + std::to_string(i) + " [" + p;
        for (int k = 1; k < 10; ++k) text += ", " + p;
        text += "]\n";
    }
    EXPECT_EQ(errorOf([&] { parse(text); }),
              "h.yaml:8:10: error: the document has more than 2000000 nodes, its aliases "
              "expanded (a show of 180,000 keys has about that many)");
    // Aliases as shows use them, to share a value, are fine.
    const Show ok = parse(
        "show: {name: share, duration: 1}\n"
        "stars:\n  - {name: a, position: &p [1, 2, 3]}\n  - {name: b, position: *p}\n");
    EXPECT_EQ(ok.evaluateFrame(0).stars[1].position, glm::dvec3(1, 2, 3));
}

TEST(HostileShow, AMillionMistakesAreRefusedAfterAHundred) {
    // A million unknown keys took 2.8 s and made a 64 MB message; checking stops after 100.
    std::string text = "show: {name: many, duration: 1}\n";
    for (int i = 0; i < 1000; ++i) text += "k" + std::to_string(i) + ": 1\n";
    try {
        parse(text);
        FAIL() << "accepted";
    } catch (const ShowError& e) {
        ASSERT_EQ(e.errors().size(), k_maxShowErrors + 1);
        EXPECT_STREQ(e.errors()[0].what(), "h.yaml:2:1: error: unknown key 'k0' at the top level");
        EXPECT_STREQ(e.errors().back().what(),
                     "h.yaml:102:1: error: more errors: checking stopped here, after 100 errors");
    }
}

TEST(HostileShow, SubnormalNumbersAreFiniteNumbers) {
    // 5e-324 was "must be a finite number" (strtod's ERANGE on underflow).
    const Show show = parse("show: {name: tiny, duration: 1}\nnebula: {interstellar_extinction: 5e-324}\n");
    EXPECT_EQ(show.evaluateFrame(0).nebula.interstellarExtinction, 5e-324);
    EXPECT_GT(show.evaluateFrame(0).nebula.interstellarExtinction, 0.0);
}

TEST(HostileShow, HugeAndTinyQuaternionsAreRotationsNotZero) {
    // {w: 1e308} was "the zero quaternion" (its length overflowed); as a key it aborted the
    // process in OrientationCurve.
    for (const char* w : {"1e308", "1.7e308", "5e-324"}) {
        const std::string one = std::string(
                                    "show: {name: q, duration: 1}\ncamera: {orientation: "
                                    "{w: ") +
                                w + ", x: 0, y: 0, z: 0}}\n";
        EXPECT_EQ(parse(one).evaluateFrame(0).camera.orientation, glm::dquat(1, 0, 0, 0)) << w;
        const std::string keys =
            std::string(
                "show: {name: q, duration: 2}\ncamera:\n  orientation: {keys: [{t: 0, "
                "value: {w: ") +
            w + ", x: 0, y: 0, z: 0}}, {t: 2, value: {w: 0, x: 0, y: " + w + ", z: 0}}]}\n";
        const glm::dquat mid = parse(keys).evaluateTime(1.0).camera.orientation;
        EXPECT_NEAR(glm::length(mid), 1.0, 1e-12) << w;
        EXPECT_NEAR(mid.w, std::sqrt(0.5), 1e-12) << w;  // halfway to 180 degrees about y
        EXPECT_NEAR(mid.y, std::sqrt(0.5), 1e-12) << w;
    }
    EXPECT_EQ(errorOf([&] {
                  parse(
                      "show: {name: q, duration: 1}\ncamera: {orientation: {w: 0, x: 0, y: 0, "
                      "z: 0}}\n");
              }),
              "h.yaml:2:23: error: 'camera.orientation' must not be the zero quaternion");
}

TEST(HostileShow, LookAtIsAUnitRotationAtTheSchemasLimits) {
    // Positions are limited to 1e9 pc (schema.cpp) so that the look-at frame stays finite; at
    // 1.7e308 target - eye overflowed and the frame rendered black.
    const double far = 1e9;
    for (const glm::dvec3& eye :
         {glm::dvec3(far), glm::dvec3(-far, far, -far), glm::dvec3(far, 0, 0)}) {
        for (const glm::dvec3& target : {-eye, glm::dvec3(0.0), eye + glm::dvec3(0, 1e-3, 0)}) {
            const glm::dquat q =
                lookAtOrientation(eye, target, glm::dvec3(0, far, 0), glm::dvec3(0));
            EXPECT_TRUE(std::isfinite(q.w) && std::isfinite(q.x) && std::isfinite(q.y) &&
                        std::isfinite(q.z));
            EXPECT_NEAR(glm::length(q), 1.0, 1e-12);
        }
    }
}

TEST(HostileShow, LongValuesAreAbbreviatedInMessages) {
    // A 1 MB scalar made a 1 MB message; 60 characters say what it is.
    const std::string big(1000000, '7');
    EXPECT_EQ(
        errorOf([&] { parse("show: {name: long, duration: 1, fps: x" + big + "}\n"); }),
        "h.yaml:1:38: error: 'show.fps' must be a number, not 'x" + std::string(56, '7') + "...'");
}

}  // namespace
}  // namespace dustdome::timeline
