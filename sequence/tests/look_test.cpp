// The dome-look measures (look.h) on display images whose answers are known. No GL.
#include "dustdome/sequence/look.h"

#include <gtest/gtest.h>

#include <cmath>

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

}  // namespace
}  // namespace dustdome::sequence
