// The ray-caster's rays for a domemaster view (fisheye/domemaster_rays.h), pasted into
// march.comp (and the stars' point_images.comp) in place of render/rays.glsl: uv is the view's
// normalized point (v down), the mapping's v is up; parameters.x is FOV/2 in radians,
// parameters.y the rim's feather in pixels.
#include "fisheye/domemaster_mapping.glsl"

bool generateRay(vec2 uv, vec4 parameters, out vec3 local) {
    return domeDirection(vec2(uv.x, -uv.y), parameters.x, local);
}

// What the stars' footprints need besides (render/gpu_point_images.h; the CPU's twins are
// DomemasterRays' directionPastEdge, solidAngleDensity and hasRay, and fisheye::rimAlpha):
// the mapping continued past the rim,
bool generateRayPastEdge(vec2 uv, vec4 parameters, out vec3 local) {
    return domeDirectionPastRim(vec2(uv.x, -uv.y), parameters.x, local);
}
// dΩ / (du dv) at uv,
float raySolidAngleDensity(vec2 uv, vec4 parameters) {
    return domeSolidAngleDensity(length(uv), parameters.x);
}
// whether pixel xy of a size² image has a ray, decided exactly as the CPU's double test
// (|uv| ≤ 1 at the pixel's centre) in integers: (2x + 1 − N)² + (2y + 1 − N)² ≤ N², where a
// float square root could flip a pixel whose centre lies within 1e-7 of the rim (unsigned: exact
// for pixels of images up to 32768 wide),
bool rayAtPixel(ivec2 xy, ivec2 size) {
    uint a = uint(abs(2 * xy.x + 1 - size.x)), b = uint(abs(2 * xy.y + 1 - size.y));
    return a * a + b * b <= uint(size.x) * uint(size.x);
}
// and the alpha the frame's colour is premultiplied by at a pixel that has a ray (fisheye::rimAlpha
// at its centre: 1 without a feather, where rayAtPixel has decided).
float rayCoverage(ivec2 xy, ivec2 size, vec4 parameters) {
    if (parameters.y <= 0.0) return 1.0;
    return domeRimAlpha(vec2(xy) + 0.5, float(size.x), parameters.y);
}
