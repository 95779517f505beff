// The transport and the parameter overrides: pure logic, no window.
#include "dustdome/preview/playback.h"
#include "dustdome/preview/parameters.h"
#include "dustdome/testing/error_of.h"

#include <gtest/gtest.h>

namespace dustdome::preview {
namespace {

TEST(Playback, AdvancesWholeFramesAtTheShowsRateAndWrapsInTheLoop) {
    Playback p(0, 9, 10.0);
    EXPECT_FALSE(p.advance(1.0));  // paused
    p.setPlaying(true);
    EXPECT_FALSE(p.advance(0.05));  // half a frame at 10 fps
    EXPECT_TRUE(p.advance(0.05));
    EXPECT_EQ(p.frame(), 1);
    p.setLoopIn(3);
    p.setLoopOut(5);
    p.scrub(5);
    p.setPlaying(true);
    EXPECT_TRUE(p.advance(0.2));  // two frames: 5 -> 3 -> 4
    EXPECT_EQ(p.frame(), 4);
    p.step(-1);
    p.step(-1);
    EXPECT_EQ(p.frame(), 5);  // 4 -> 3 -> wraps to 5
    p.clearLoop();
    p.scrub(42);
    EXPECT_EQ(p.frame(), 9);
}

TEST(Playback, JumpsBetweenKeysAndKeepsTheLoopOrdered) {
    Playback p(0, 100, 30.0);
    const std::vector<std::int64_t> keys{0, 20, 60};
    p.scrub(10);
    p.jumpToKey(+1, keys);
    EXPECT_EQ(p.frame(), 20);
    p.jumpToKey(+1, keys);
    EXPECT_EQ(p.frame(), 60);
    p.jumpToKey(+1, keys);
    EXPECT_EQ(p.frame(), 60);  // no later key
    p.jumpToKey(-1, keys);
    EXPECT_EQ(p.frame(), 20);
    p.setLoopOut(10);
    p.setLoopIn(50);  // given the wrong way round
    EXPECT_EQ(p.loopIn(), 10);
    EXPECT_EQ(p.loopOut(), 50);
    p.setRange(0, 30, 30.0);
    EXPECT_EQ(p.loopOut(), 30);
    EXPECT_EQ(p.frame(), 20);
}

TEST(Parameters, OverridesApplyToTheEvaluatedStateAndClampToTheirRanges) {
    scene::SceneState s;
    s.nebula.optics.albedo = 0.6;
    s.stars.resize(2);
    s.stars[0].luminosity = 100;
    s.stars[1].colorMode = scene::StarColorMode::Rgb;
    render::MarchSettings m;
    ParameterOverrides o;
    o.nudge(Parameter::Albedo, +1, s, m);
    EXPECT_DOUBLE_EQ(*o.get(Parameter::Albedo), 0.65);
    o.set(Parameter::G, 2.0);
    EXPECT_DOUBLE_EQ(*o.get(Parameter::G), 0.95);
    o.set(Parameter::StarTemperature, 15700);
    o.set(Parameter::StarBrightness, 2.0);
    o.set(Parameter::MultiresLevels, 2.4);
    o.apply(s);
    EXPECT_DOUBLE_EQ(s.nebula.optics.albedo, 0.65);
    EXPECT_DOUBLE_EQ(s.nebula.optics.g, 0.95);
    EXPECT_EQ(s.stars[1].colorMode, scene::StarColorMode::Temperature);
    EXPECT_DOUBLE_EQ(s.stars[1].temperatureK, 15700);
    EXPECT_DOUBLE_EQ(s.stars[0].luminosity, 200);
    EXPECT_EQ(o.multiresLevels(), 2);
    EXPECT_EQ(testing::errorOf([] { parameterByName("gamma"); }),
              "unknown parameter 'gamma' (parameters: albedo, g, rv, star_temperature, "
              "star_brightness, density_scale, exposure, multires)");
}

}  // namespace
}  // namespace dustdome::preview
