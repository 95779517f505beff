#include "dustdome/scene/scene.h"
#include "dustdome/scene/scene_json.h"

#include <gtest/gtest.h>

namespace dustdome::scene {
namespace {

TEST(FramePath, Placeholders) {
    Output o;
    EXPECT_EQ(framePath(o, "orion", 42, ImageFormat::Exr), "orion.00042.exr");
    o.pattern = "{show}/{frame}.{ext}";
    EXPECT_EQ(framePath(o, "m78", 7, ImageFormat::Png), "m78/7.png");
    o.pattern = "f{frame:08d}";
    EXPECT_EQ(framePath(o, "x", 123456, ImageFormat::Exr), "f00123456");
}

TEST(FramePath, BadPatterns) {
    EXPECT_EQ(checkFramePattern("{show}.{frame:05d}.{ext}"), "");
    EXPECT_EQ(checkFramePattern("{show}.exr"),
              "needs a {frame} placeholder so that frames get distinct names");
    EXPECT_EQ(checkFramePattern("{frame:5d}"),
              "bad format '{frame:5d}': only {frame:0Nd} with 1 <= N <= 18 takes a format");
    EXPECT_EQ(checkFramePattern("{frame}.{name}"),
              "unknown placeholder '{name}' (known: {show}, {frame}, {frame:0Nd}, {ext})");
    EXPECT_EQ(checkFramePattern("{frame"), "unmatched '{' at character 1");
}

TEST(SceneJson, QuaternionsAreNamedAndNumbersRoundTrip) {
    SceneState s;
    s.camera.orientation = glm::dquat(0.5, -0.5, 0.5, 0.5);
    s.nebula.optics.albedo = 0.1;
    const std::string json = toJson(s);
    EXPECT_NE(json.find("\"orientation\": {\"w\": 0.5, \"x\": -0.5, \"y\": 0.5, \"z\": 0.5}"),
              std::string::npos)
        << json;
    EXPECT_NE(json.find("\"albedo\": 0.10000000000000001"), std::string::npos);
    EXPECT_EQ(json.back(), '\n');
}

}  // namespace
}  // namespace dustdome::scene
