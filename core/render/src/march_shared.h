#pragma once
// The march's constants and closed forms that the CPU reference shares with march.comp, compiled
// as C++ in double (shaders/render/march_shared.glsl).
#include <glm/geometric.hpp>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace dustdome::render::march {
using glm::dot;
using std::abs;
using std::acos;
using std::clamp;
using std::ceil;
using std::cos;
using std::exp;
using std::log;
using std::max;
using std::min;
using std::sin;
using std::sqrt;
// GLSL's roundEven: the default floating-point rounding, to nearest with ties to even.
inline double roundEven(double x) { return std::nearbyint(x); }
#include "render/march_shared.glsl"
}  // namespace dustdome::render::march
