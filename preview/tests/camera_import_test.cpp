// Camera paths from .chan and CSV files (camera_import.h): the Euler convention, the parsers'
// errors, and the keys written into a show.
#include "dustdome/preview/camera_import.h"

#include "dustdome/base/error.h"
#include "dustdome/testing/error_of.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include <unistd.h>

namespace dustdome::preview {
namespace {
namespace fs = std::filesystem;
using testing::errorOf;

glm::dvec3 forward(const glm::dquat& q) { return q * glm::dvec3(0, 0, -1); }

TEST(CameraImport, EulerAnglesFollowTheDocumentedOrder) {
    // A yaw of +90° about +Y turns the camera's view (−Z) to −X.
    const glm::dvec3 f = forward(eulerToQuaternion({0, 90, 0}, "zxy"));
    EXPECT_NEAR(f.x, -1, 1e-12);
    EXPECT_NEAR(f.z, 0, 1e-12);
    // A pitch of +90° about +X turns it to +Y (up).
    EXPECT_NEAR(forward(eulerToQuaternion({90, 0, 0}, "xyz")).y, 1, 1e-12);
    // Order matters: "zxy" applies Z, then X, then Y: R = Ry(90) Rx(90). Rx(90) takes −Z to +Y,
    // and Ry leaves +Y: the view is up. "yxz" (Y first) takes −Z to −X, and Rx(90) leaves −X.
    EXPECT_NEAR(forward(eulerToQuaternion({90, 90, 0}, "zxy")).y, 1, 1e-12);
    EXPECT_NEAR(forward(eulerToQuaternion({90, 90, 0}, "yxz")).x, -1, 1e-12);
    EXPECT_NE(errorOf([] { eulerToQuaternion({0, 0, 0}, "xxy"); }).find("rotation order 'xxy'"), std::string::npos);
}

class CameraImportFiles : public ::testing::Test {
protected:
    void SetUp() override {
        dir = fs::temp_directory_path() / ("dustdome-camera-import-" + std::to_string(::getpid()));
        fs::create_directories(dir);
    }
    void TearDown() override { fs::remove_all(dir); }
    fs::path write(const std::string& name, const std::string& text) {
        std::ofstream(dir / name) << text;
        return dir / name;
    }
    fs::path dir;
};

TEST_F(CameraImportFiles, ChanAndCsvGiveTheSameKeys) {
    const fs::path chan = write("cam.chan", "# Nuke\n1 0 0 10 0 0 0 50\n13 1 2 3 0 90 0 50\n");
    const fs::path csv = write("cam.csv", "t, x, y, z, rx, ry, rz\n0.5,0,0,10,0,0,0\n6.5,1,2,3,0,90,0\n");
    const auto a = readCameraPath(chan, 2.0), b = readCameraPath(csv, 2.0);
    ASSERT_EQ(a.size(), 2u);
    ASSERT_EQ(b.size(), 2u);
    for (std::size_t i = 0; i < 2; ++i) {
        EXPECT_EQ(a[i].frame, b[i].frame);  // t = 6.5 s at 2 fps is frame 13
        EXPECT_EQ(a[i].position, b[i].position);
        EXPECT_NEAR(glm::length(forward(a[i].orientation) - forward(b[i].orientation)), 0, 1e-12);
    }
    EXPECT_EQ(a[1].frame, 13);
    EXPECT_NEAR(forward(a[1].orientation).x, -1, 1e-12);
}

TEST_F(CameraImportFiles, BadLinesAreNamed) {
    EXPECT_NE(errorOf([&] { readCameraPath(write("a.chan", "1 0 0 10 0 0 0\n2 0 x 1 0 0 0\n"), 24); })
                  .find("a.chan:2:1: error: 'y' is not a finite number: 'x'"),
              std::string::npos);
    EXPECT_NE(errorOf([&] { readCameraPath(write("b.chan", "5 0 0 10 0 0 0\n5 0 0 9 0 0 0\n"), 24); })
                  .find("b.chan:2:1: error: frame 5 is not after the previous line's 5"),
              std::string::npos);
    EXPECT_NE(errorOf([&] { readCameraPath(write("c.csv", "frame,x,y,z,rx,ry\n"), 24); })
                  .find("c.csv:1:1: error: the CSV header has no column 'rz'"),
              std::string::npos);
    EXPECT_NE(errorOf([&] { readCameraPath(write("d.chan", "1 0 0\n"), 24); }).find("no value for 'z'"),
              std::string::npos);
    EXPECT_NE(errorOf([&] { readCameraPath(write("e.txt", "1 0 0 1 0 0 0\n"), 24); }).find("unknown type '.txt'"),
              std::string::npos);
}

TEST_F(CameraImportFiles, TheKeysGoIntoTheShowAndEvaluateBack) {
    const fs::path show = write("show.yaml", "version: 1\nshow: {name: s, fps: 2, frame_start: 0, frame_end: 20}\n"
                                             "camera:\n  position: [0, 0, 10]\n");
    const auto path = readCameraPath(write("cam.chan", "0 0 0 10 0 0 0\n10 1 2 3 0 90 0\n20 4 0 0 -30 0 0\n"), 2);
    std::vector<CameraKey> keys;
    for (const auto& s : path) keys.push_back({s.frame, s.position, s.orientation, {}});
    const timeline::Show loaded = writeCameraKeyframes(show, keys);
    // The keys are written with 7 significant digits (show_edit.cpp): each quaternion component
    // within 5e-8 of its value, the view direction within a few 1e-7.
    for (const auto& s : path) {
        const scene::SceneState st = loaded.evaluateFrame(s.frame);
        EXPECT_NEAR(glm::length(st.camera.position - s.position), 0, 1e-9) << s.frame;
        EXPECT_NEAR(glm::length(forward(st.camera.orientation) - forward(s.orientation)), 0, 4e-7) << s.frame;
    }
}

}  // namespace
}  // namespace dustdome::preview
