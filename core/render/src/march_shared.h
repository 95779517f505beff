#pragma once
// The march's constants and closed forms that the CPU reference shares with march.comp, compiled
// as C++ in double (shaders/render/march_shared.glsl).
#include <glm/vec3.hpp>

#include <algorithm>
#include <cmath>

namespace dustdome::render::march {
using std::exp;
using std::log;
using std::max;
using std::min;
#include "render/march_shared.glsl"
}  // namespace dustdome::render::march
