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

TEST(ShowEdit, AFlowStyleCameraGetsFlowKeysAndNewPairsInPlace) {
    const std::string text = fixture("flow_camera.yaml");
    const timeline::Show show = parse(text);
    const glm::dquat q = glm::angleAxis(glm::radians(90.0), glm::dvec3(0, 1, 0));
    // A key after the first frame: the constant and the missing orientation become key lists.
    const std::string out =
        insertCameraKey(text, "flow_camera.yaml", show.info(), key(4, {1, 1, 1}, q));
    EXPECT_EQ(out, replaced(text, "camera: {position: [0, 0, 9]}\n",
                            "camera: {position: {keys: [{frame: 0, value: [0, 0, 9]}, {frame: 4, "
                            "value: [1, 1, 1]}]}, orientation: {keys: [{frame: 0, value: {w: 1, "
                            "x: 0, y: 0, z: 0}}, {frame: 4, value: {w: 0.7071068, x: 0, y: "
                            "0.7071068, z: 0}}]}}\n"));
    const timeline::Show edited = parse(out);
    EXPECT_EQ(edited.evaluateFrame(4).camera.position, glm::dvec3(1, 1, 1));
    EXPECT_NEAR(std::abs(glm::dot(edited.evaluateFrame(4).camera.orientation, q)), 1.0, 1e-6);
    EXPECT_EQ(edited.evaluateFrame(0).camera.position, glm::dvec3(0, 0, 9));

    // At the first frame: the constant is replaced, the orientation a new constant pair.
    const std::string first =
        insertCameraKey(text, "flow_camera.yaml", show.info(), key(0, {1, 1, 1}, q));
    EXPECT_EQ(first, replaced(text, "camera: {position: [0, 0, 9]}\n",
                              "camera: {position: [1, 1, 1], orientation: {w: 0.7071068, x: 0, "
                              "y: 0.7071068, z: 0}}\n"));
    EXPECT_EQ(parse(first).evaluateFrame(0).camera.position, glm::dvec3(1, 1, 1));
}

TEST(ShowEdit, AFlowCameraOverSeveralLinesKeepsItsLayoutAndComments) {
    const std::string text = fixture("flow_camera_lines.yaml");
    const timeline::Show show = parse(text);
    CameraKey k = key(5, {2, 0, 9});
    k.lookAt = {1, 0, 0};
    const std::string out = insertCameraKey(text, "flow_camera_lines.yaml", show.info(), k);
    std::string expected =
        replaced(text, "{t: 1, value: [1, 0, 9]}]},   # a flow key list\n",
                 "{frame: 5, value: [2, 0, 9]}, {t: 1, value: [1, 0, 9]}]},   # a flow key list\n");
    expected = replaced(expected, "  look_at: [0, 0, 0],   # the nebula's centre\n",
                        "  look_at: {keys: [{frame: 0, value: [0, 0, 0]}, {frame: 5, value: [1, "
                        "0, 0]}]},   # the nebula's centre\n");
    EXPECT_EQ(out, expected);
    const scene::SceneState s = parse(out).evaluateFrame(5);
    EXPECT_EQ(s.camera.position, glm::dvec3(2, 0, 9));
    EXPECT_EQ(s.camera.target, glm::dvec3(1, 0, 0));
    // A key at an existing key's time replaces it, in the flow list.
    const std::string again =
        insertCameraKey(out, "flow_camera_lines.yaml", parse(out).info(), key(10, {3, 0, 9}));
    EXPECT_NE(again.find("{frame: 5, value: [2, 0, 9]}, {frame: 10, value: [3, 0, 9]}]},   #"),
              std::string::npos)
        << again;
    EXPECT_EQ(parse(again).evaluateFrame(10).camera.position, glm::dvec3(3, 0, 9));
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
