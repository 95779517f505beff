// The dome-look measures (look.h) on display images whose answers are known. No GL.
#include "dustdome/sequence/look.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace dustdome::sequence {
namespace {

// A 200² domemaster preview: left half of the dome encoded 0.5 (linear 0.214, above 5% of
// white), right half 0.1 (linear 0.0100, visible but below 5%), a 6-pixel square at full code
// value around a "star" at the zenith, and outside the circle alpha 0.
image::Image preview(const fisheye::DomemasterSpec& spec) {
    image::Image img(spec.size, spec.size, {"R", "G", "B", "A"});
    for (int y = 0; y < spec.size; ++y)
        for (int x = 0; x < spec.size; ++x) {
            const float a = float(fisheye::rimAlpha(spec, {x + 0.5, y + 0.5}) >= 0.5);
            const bool core = std::abs(x + 0.5 - spec.size / 2.0) < 3 && std::abs(y + 0.5 - spec.size / 2.0) < 3;
            const float v = core ? 1.0f : x < spec.size / 2 ? 0.5f : 0.1f;
            for (std::size_t c = 0; c < 3; ++c) img.at(x, y, c) = v;
            img.at(x, y, 3) = a;
        }
    return img;
}

TEST(Look, FractionsAndSpreadOfAKnownImage) {
    const fisheye::DomemasterSpec spec{200, 180, 0};
    const image::Image img = preview(spec);
    // Without a star the clipped square counts (36 of about π·100² = 31416 dome pixels).
    const LookMetrics all = measureLook(img, spec, {});
    EXPECT_NEAR(all.clippedFraction, 36.0 / all.domePixels, 1e-12);
    EXPECT_NEAR(all.brightFraction, 0.5, 0.01);
    EXPECT_NEAR(all.visibleFraction, 1.0, 1e-12);
    // The spread: 5th percentile in the dim half, 95th in the bright one (sRGB EOTF of 0.1 and
    // 0.5: 0.010023 and 0.214041).
    EXPECT_NEAR(all.spreadDecades, std::log10(0.214041 / 0.0100231), 1e-4);
    // A star at the dome's centre: its core (4° here, beyond the square's corner pixel centres
    // at 2.5·√2 pixels of 0.9°, 3.2°) is left out, and nothing else clips.
    const auto zenith = fisheye::imageToDome(spec, {100, 100});
    ASSERT_TRUE(zenith);
    const LookMetrics starred = measureLook(img, spec, {*zenith}, 4.0);
    EXPECT_EQ(starred.clippedFraction, 0.0);
    EXPECT_EQ(starred.domePixels, all.domePixels) << "the core is left out of the fractions, not the dome";
    EXPECT_NEAR(starred.brightFraction, 0.5, 0.01);
}

TEST(Look, AStarIsWhereTheDomemasterPutsIt) {
    scene::SceneState s;
    s.camera.position = {0, 0, 0};
    s.stars.push_back(scene::Star{.name = "ahead", .position = {0, 0, -5}});
    s.stars.push_back(scene::Star{.name = "above", .position = {0, 3, 0}});
    const fisheye::DomemasterSpec spec{512, 180, 0};
    const std::vector<glm::dvec3> d = starDomeDirections(s, spec);
    ASSERT_EQ(d.size(), 2u);
    // The camera's forward (−Z) appears at the tilt's elevation (0: the horizon at the image's
    // bottom edge, DESIGN.md), its up (+Y) at the zenith, the image centre.
    const auto ahead = fisheye::domeToImage(spec, d[0]);
    const auto above = fisheye::domeToImage(spec, d[1]);
    ASSERT_TRUE(ahead && above);
    EXPECT_NEAR(above->x, 256, 1e-6);
    EXPECT_NEAR(above->y, 256, 1e-6);
    EXPECT_NEAR(ahead->x, 256, 1e-6);
    EXPECT_NEAR(ahead->y, 512, 1e-6);
}

// E(B−R) against the thin twin: the preview above picks the pixels (its bright left half; the
// right half is below 5% of white and left out). In the left half's top quarter of rows the
// frame's R/B is twice the thin frame's (E = 2.5 log10 2 = 0.7526 mag), in the rest of the left
// half 1.1 times (0.1035 mag: reddened, not deeply), whatever the thin frame's own colour.
TEST(Look, ReddeningIsTheColourExcessOverTheThinDust) {
    const fisheye::DomemasterSpec spec{200, 180, 0};
    const image::Image shown = preview(spec);
    image::Image frame(spec.size, spec.size, {"R", "G", "B", "A"}), thin = frame;
    for (int y = 0; y < spec.size; ++y)
        for (int x = 0; x < spec.size; ++x) {
            const float thinR = 0.02f + 0.001f * float(x), thinB = 0.05f;  // a bluish, varying veil
            const float ratio = y < spec.size / 4 ? 2.0f : 1.1f;
            thin.at(x, y, 0) = thinR, thin.at(x, y, 2) = thinB;
            frame.at(x, y, 0) = 300.0f * ratio * thinR, frame.at(x, y, 2) = 300.0f * thinB;  // any brightness
        }
    image::Image map;
    const ReddeningMetrics r = measureReddening(frame, thin, shown, spec, {}, k_lookStarCoreDegrees, &map);
    // The left half of the dome, within a few rim pixels of π·100²/2.
    EXPECT_NEAR(r.measured, std::numbers::pi * 100 * 100 / 2, 150);
    // Rows y < 50: the left half of the circular segment beyond 50 pixels (d = R/2) from the
    // centre, R²(acos(d/R) − (d/R)√(1 − d²/R²))/2, over the half-disc's πR²/2.
    const double segment = std::acos(0.5) - 0.5 * std::sqrt(0.75);
    const double topShare = segment / std::numbers::pi;
    EXPECT_NEAR(r.deeplyReddened, topShare, 0.01);
    EXPECT_NEAR(r.reddened, 1.0, 1e-12);
    EXPECT_NEAR(r.medianExcess, 2.5 * std::log10(1.1), 1e-5);
    EXPECT_NEAR(r.p95Excess, 2.5 * std::log10(2.0), 1e-5);
    ASSERT_EQ(map.width, spec.size);
    EXPECT_NEAR(map.at(60, 30, 0), 2.5 * std::log10(2.0), 1e-5);
    EXPECT_NEAR(map.at(60, 100, 0), 2.5 * std::log10(1.1), 1e-5);
    EXPECT_TRUE(std::isnan(map.at(150, 100, 0))) << "the dim half is not measured";
    EXPECT_TRUE(std::isnan(map.at(0, 0, 0))) << "outside the dome";
}

}  // namespace
}  // namespace dustdome::sequence
