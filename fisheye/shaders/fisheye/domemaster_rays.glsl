// The ray-caster's rays for a domemaster view (fisheye/domemaster_rays.h), pasted into
// march.comp in place of render/rays.glsl: uv is the view's normalized point (v down), the
// mapping's v is up; parameters.x is FOV/2 in radians.
#include "fisheye/domemaster_mapping.glsl"

bool generateRay(vec2 uv, vec4 parameters, out vec3 local) {
    return domeDirection(vec2(uv.x, -uv.y), parameters.x, local);
}
