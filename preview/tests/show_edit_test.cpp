// The camera keyframe writer: text edits that keep every other byte of the show file, checked on
// fixture files against the exact expected text, then loaded and evaluated.
#include "dustdome/preview/show_edit.h"
#include "dustdome/base/atomic_file.h"
#include "dustdome/testing/error_of.h"

#include <gtest/gtest.h>

#include <glm/gtc/quaternion.hpp>

#include <filesystem>

namespace dustdome::preview {
namespace {

namespace fs = std::filesystem;

std::string fixture(const std::string& name) {
    return readFile(fs::path("preview/tests/data") / name);
}

timeline::Show parse(const std::string& text) {
    return timeline::Show::parse(text, "edited.yaml", "preview/tests/data");
}

// Replaces the one occurrence of `from` in text by `to` (the expected edit).
std::string replaced(std::string text, const std::string& from, const std::string& to) {
    const std::size_t at = text.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    EXPECT_EQ(text.find(from, at + 1), std::string::npos) << from;
    return text.replace(at, from.size(), to);
}

CameraKey key(std::int64_t frame, glm::dvec3 p, glm::dquat q = {1, 0, 0, 0}) {
    CameraKey k;
    k.frame = frame;
    k.position = p;
    k.orientation = q;
    return k;
}

TEST(ShowEdit, BlockKeysGetALineWithTheirIndentationAndAMissingOrientationGetsKeys) {
    const std::string text = fixture("orbit.yaml");
    const timeline::Show show = parse(text);
    const glm::dquat q = glm::angleAxis(glm::radians(30.0), glm::dvec3(0, 1, 0));
    const std::string out =
        insertCameraKey(text, "orbit.yaml", show.info(), key(10, {1, 0.5, 8.5}, q));
    std::string expected = replaced(text, "      - {t: 1.5, value: [2, 1, 8]}\n",
                                    "      - {frame: 10, value: [1, 0.5, 8.5]}\n"
                                    "      - {t: 1.5, value: [2, 1, 8]}\n");
    expected = replaced(expected, "  exposure: 1          # stops\n",
                        "  exposure: 1          # stops\n"
                        "  orientation:\n"
                        "    keys:\n"
                        "      - {frame: 0, value: {w: 1, x: 0, y: 0, z: 0}}\n"
                        "      - {frame: 10, value: {w: 0.9659258, x: 0, y: 0.258819, z: 0}}\n");
    EXPECT_EQ(out, expected);

    const timeline::Show edited = parse(out);
    const scene::SceneState s = edited.evaluateFrame(10);
    EXPECT_NEAR(s.camera.position.x, 1.0, 1e-12);
    EXPECT_NEAR(s.camera.position.y, 0.5, 1e-12);
    EXPECT_NEAR(s.camera.position.z, 8.5, 1e-12);
    // Seven significant digits in the file: the quaternion to about 1e-7.
    EXPECT_NEAR(std::abs(glm::dot(s.camera.orientation, q)), 1.0, 1e-6);
    // Frame 0 keeps the show's camera.
    const scene::SceneState s0 = edited.evaluateFrame(0);
    EXPECT_EQ(s0.camera.position, glm::dvec3(0, 0, 9));
    EXPECT_NEAR(std::abs(s0.camera.orientation.w), 1.0, 1e-15);
}

TEST(ShowEdit, AKeyAfterTheLastGoesBelowItAndOneAtAKeysTimeReplacesIt) {
    const std::string text = fixture("orbit.yaml");
    const timeline::Show show = parse(text);
    const std::string after = insertCameraKey(text, "orbit.yaml", show.info(), key(19, {3, 3, 3}));
    EXPECT_NE(
        after.find("      - {t: 1.5, value: [2, 1, 8]}\n      - {frame: 19, value: [3, 3, 3]}\n"),
        std::string::npos);
    // t: 1.5 at 10 fps is frame 15: replaced in place, with the comment of the other key kept.
    const std::string same = insertCameraKey(text, "orbit.yaml", show.info(), key(15, {5, 5, 5}));
    EXPECT_NE(same.find("      - {frame: 15, value: [5, 5, 5]}\n  exposure: 1          # stops\n"),
              std::string::npos);
    EXPECT_EQ(same.find("{t: 1.5"), std::string::npos);
    EXPECT_EQ(parse(same).evaluateFrame(15).camera.position, glm::dvec3(5, 5, 5));
    // Before the first key: a line above it.
    const std::string before = insertCameraKey(text, "orbit.yaml", show.info(), key(-2, {7, 7, 7}));
    EXPECT_NE(before.find("    keys:\n      - {frame: -2, value: [7, 7, 7]}\n      - {t: 0,"),
              std::string::npos);
}

TEST(ShowEdit, FlowKeysGetAFlowItemAndAOneLineConstantBecomesBlockKeys) {
    const std::string text = fixture("flow_keys.yaml");
    const timeline::Show show = parse(text);
    const glm::dquat q = glm::angleAxis(glm::radians(-90.0), glm::dvec3(1, 0, 0));
    const std::string out =
        insertCameraKey(text, "flow_keys.yaml", show.info(), key(12, {2, 0, 9}, q));
    std::string expected =
        replaced(text, "{frame: 5, value: [1, 0, 9]}]}",
                 "{frame: 5, value: [1, 0, 9]}, {frame: 12, value: [2, 0, 9]}]}");
    expected = replaced(expected, "  orientation: {w: 1, x: 0, y: 0, z: 0}   # looking along -Z\n",
                        "  orientation:\n"
                        "    keys:\n"
                        "      - {frame: 0, value: {w: 1, x: 0, y: 0, z: 0}}\n"
                        "      - {frame: 12, value: {w: 0.7071068, x: -0.7071068, y: 0, z: 0}}   # "
                        "looking along -Z\n");
    EXPECT_EQ(out, expected);
    const scene::SceneState s = parse(out).evaluateFrame(12);
    EXPECT_EQ(s.camera.position, glm::dvec3(2, 0, 9));
    EXPECT_NEAR(std::abs(glm::dot(s.camera.orientation, q)), 1.0, 1e-6);
}

TEST(ShowEdit, ALookAtShowGetsALookAtKeyAndAKeyAtTheFirstFrameReplacesAConstant) {
    const std::string text = fixture("look_at.yaml");
    const timeline::Show show = parse(text);
    CameraKey k = key(0, {1, 2, 3});
    k.lookAt = {0, 0, -1};
    const std::string out = insertCameraKey(text, "look_at.yaml", show.info(), k);
    std::string expected = replaced(text, "  position: [0, 0, 9]\n", "  position: [1, 2, 3]\n");
    expected = replaced(expected, "  look_at: [0, 0, 0]   # the nebula's centre\n",
                        "  look_at: [0, 0, -1]   # the nebula's centre\n");
    EXPECT_EQ(out, expected);
    const scene::SceneState s = parse(out).evaluateFrame(0);
    EXPECT_EQ(s.camera.aim, scene::CameraAim::LookAt);
    EXPECT_EQ(s.camera.target, glm::dvec3(0, 0, -1));
}

TEST(ShowEdit, AFlowStyleCameraCannotGetNewLines) {
    const std::string text = fixture("flow_camera.yaml");
    const timeline::Show show = parse(text);
    EXPECT_EQ(testing::errorOf([&] {
                  insertCameraKey(text, "flow_camera.yaml", show.info(), key(4, {1, 1, 1}));
              }),
              "flow_camera.yaml:3:9: error: camera: a flow-style section cannot get a new line for "
              "'orientation'; write it as a block");
}

TEST(ShowEdit, KeyFramesListsEveryAnimatedParametersKeysInFrames) {
    const std::string text = fixture("flow_keys.yaml");
    EXPECT_EQ(keyFrames(text, "flow_keys.yaml", 10.0), (std::vector<std::int64_t>{0, 5}));
    EXPECT_EQ(keyFrames(fixture("orbit.yaml"), "orbit.yaml", 10.0),
              (std::vector<std::int64_t>{0, 15}));
}

TEST(ShowEdit, WriteCameraKeyframeReplacesTheFileAndReturnsTheReloadedShow) {
    const fs::path dir =
        fs::temp_directory_path() / ("dustdome_preview_edit_" + std::to_string(::getpid()));
    fs::create_directories(dir);
    const fs::path file = dir / "orbit.yaml";
    fs::copy_file("preview/tests/data/orbit.yaml", file, fs::copy_options::overwrite_existing);
    const timeline::Show show = writeCameraKeyframe(file, key(5, {4, 4, 4}));
    EXPECT_EQ(show.evaluateFrame(5).camera.position, glm::dvec3(4, 4, 4));
    EXPECT_NE(readFile(file).find("      - {frame: 5, value: [4, 4, 4]}\n      - {t: 1.5,"),
              std::string::npos);
    fs::remove_all(dir);
}

}  // namespace
}  // namespace dustdome::preview
