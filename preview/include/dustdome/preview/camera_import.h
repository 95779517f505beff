#pragma once
// Camera moves from where producers make them (issue 20 item 9; docs/rendering-shows.md "Camera
// paths from Nuke, Houdini or a spreadsheet"): a camera path from a Nuke/Houdini `.chan` file or
// a CSV, read into keys that show_edit.h writes into the show.
//
// Axes: those of dustdome's world and camera (docs/show-format.md: right-handed, +Y up; the camera
// looks along its local −Z with +Y up), which are Nuke's and Houdini's; positions in the show's
// units (parsecs). Rotations are Euler angles in degrees about the world axes, applied in the
// order given: order "zxy" rotates about Z first, then X, then Y, so R = R_y · R_x · R_z acting
// on column vectors (Nuke's camera default, "ZXY").
//
// .chan: one line per frame, whitespace-separated: frame tx ty tz rx ry rz [more columns,
// ignored]. CSV: a header naming the columns (frame or t; x, y, z; rx, ry, rz; any order; others
// ignored), then one row per key. Lines starting with '#' and blank lines are skipped.
#include "dustdome/preview/show_edit.h"

#include <filesystem>
#include <string>
#include <vector>

namespace dustdome::preview {

// "xyz", "xzy", "yxz", "yzx", "zxy" or "zyx" (case-insensitive); throws dustdome::Error otherwise.
glm::dquat eulerToQuaternion(const glm::dvec3& degrees, const std::string& order);

struct CameraPathSample {
    std::int64_t frame;
    glm::dvec3 position;
    glm::dquat orientation;
};

// The path in the file (.chan or .csv by extension); times in a CSV's `t` column become frames at
// fps (rounded to the nearest). Throws InputError at file:line:col for a malformed line.
std::vector<CameraPathSample> readCameraPath(const std::filesystem::path& file, double fps,
                                             const std::string& rotationOrder = "zxy");

}  // namespace dustdome::preview
