#pragma once
// Text-level edits of a show file that keep its comments and layout: everything but the inserted
// or replaced text stays byte for byte. libyaml's node marks (line, column) locate the camera's
// key lists; the new text copies the indentation of the lines around it. The edited text is
// re-validated by timeline::Show before it replaces the file.
#include "dustdome/timeline/show.h"

#include <glm/gtc/quaternion.hpp>
#include <glm/vec3.hpp>

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace dustdome::preview {

// The camera as a keyframe at one frame. Shows that aim with look_at get a look_at key (the
// target, on the view axis) instead of an orientation key, so that their aim stays a look-at.
struct CameraKey {
    std::int64_t frame = 0;
    glm::dvec3 position{0.0};
    glm::dquat orientation{1, 0, 0, 0};  // camera-local to world (docs/show-format.md)
    glm::dvec3 lookAt{0.0, 0.0, -1.0};   // used when the show's camera has look_at
};

// The text with the key written into camera.position and camera.orientation (or camera.look_at):
// - a keyed list gets a new item at its place in time (a block list a new line with the
//   indentation of its items, a flow list a new ", {...}" item); a key at the same time is
//   replaced;
// - a constant becomes a keyed list with the constant at the show's first frame and the new key
//   (just the new value when the key is at the first frame);
// - a missing orientation becomes such a list, from the default (looking along world -Z);
// - in a flow-style section `camera: {...}`, constants become `{keys: [A, B]}` in place and a
//   missing field a new `, name: ...` pair after the last one.
// Keys are written as {frame: F, value: ...}. Throws InputError (file:line:col) where the text
// cannot be edited this way (a constant written over several lines).
std::string insertCameraKey(std::string_view text, const std::string& fileName,
                            const scene::ShowInfo& info, const CameraKey& key);

// Every frame at which some animated parameter of the show has a key (t: seconds rounded to the
// nearest frame, or frame:), sorted and unique: the stops of "jump to the next key".
std::vector<std::int64_t> keyFrames(std::string_view text, const std::string& fileName, double fps);

// insertCameraKey on the file, checked by timeline::Show::parse before the file is replaced
// (atomically), then loaded again with Show::load; returns the loaded show.
timeline::Show writeCameraKeyframe(const std::filesystem::path& file, const CameraKey& key);
// The same for several keys, one atomic replacement of the file (an imported camera path).
timeline::Show writeCameraKeyframes(const std::filesystem::path& file, const std::vector<CameraKey>& keys);

}  // namespace dustdome::preview
