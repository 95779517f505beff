#pragma once
// The evaluated scene state as JSON: what `dustdome eval` prints and what frames are stamped with.
// Numbers are printed with 17 significant digits so that they read back bit-exactly; quaternions
// are objects {"w", "x", "y", "z"} so that their component order is never in doubt.
#include "dustdome/scene/scene.h"

#include <string>

namespace dustdome::scene {

std::string toJson(const SceneState& state);

}  // namespace dustdome::scene
