// The domemaster's mapping, written once for the CPU (fisheye/src/domemaster.cpp, in double) and
// the GPU (resample.comp and the ray-caster's domemaster views, fisheye/domemaster_rays.h, in
// float): DESIGN.md "Conventions", fisheye/domemaster.h. The projection lives here and nowhere
// else (issue 17 item 2); the tests compare the two executions of it.
//
// Image points p are in pixels: (0, 0) the frame's top-left corner, (size, size) its
// bottom-right. Normalized points uv: u to the right, v up, the fisheye circle of radius 1
// touching the frame's edges. Dome space: x to the viewer's right, y to the zenith, -z to the
// front of the dome (the bottom of the image).
#ifndef DUSTDOME_FISHEYE_DOMEMASTER_MAPPING
#define DUSTDOME_FISHEYE_DOMEMASTER_MAPPING
#include "common/shared.glsl"

DD_FUNC DD_VEC2 domeNormalizedPoint(DD_VEC2 p, DD_REAL size) {
    DD_REAL half_ = 0.5 * size;
    return DD_VEC2((p.x - half_) / half_, (half_ - p.y) / half_);
}

DD_FUNC DD_VEC2 domeImagePoint(DD_VEC2 uv, DD_REAL size) {
    DD_REAL half_ = 0.5 * size;
    return DD_VEC2(half_ + uv.x * half_, half_ - uv.y * half_);
}

// The mapping continued beyond the circle (r > 1) for as long as θ ≤ π: the directions the frame
// would show past its rim, for sums over a neighbourhood that the rim cuts (a star's footprint,
// render/star_image.h). Equidistant (angular) mapping: θ = r · FOV/2 from the zenith, r = |uv|;
// the in-plane direction is (u, 0, v)/r: right is +x, the front (v < 0) is -z.
DD_FUNC bool domeDirectionPastRim(DD_VEC2 uv, DD_REAL halfFov, DD_OUT(DD_VEC3) dir) {
    DD_REAL r = sqrt(uv.x * uv.x + uv.y * uv.y);
    if (r * halfFov > 3.14159265358979323846) return false;
    if (r == 0.0) {
        dir = DD_VEC3(0.0, 1.0, 0.0);
        return true;
    }
    DD_REAL theta = r * halfFov;
    DD_REAL s = sin(theta);
    dir = DD_VEC3(s * uv.x / r, cos(theta), s * uv.y / r);
    return true;
}

// The dome-space unit direction at normalized point uv, or false outside the circle.
DD_FUNC bool domeDirection(DD_VEC2 uv, DD_REAL halfFov, DD_OUT(DD_VEC3) dir) {
    if (sqrt(uv.x * uv.x + uv.y * uv.y) > 1.0) return false;
    return domeDirectionPastRim(uv, halfFov, dir);
}

// The inverse: the normalized point where dome-space direction d (unit length) appears, or false
// when it lies more than FOV/2 from the zenith. The nadir of a 360° dome maps to the whole rim;
// it gets the bottom point.
DD_FUNC bool domePoint(DD_VEC3 d, DD_REAL halfFov, DD_OUT(DD_VEC2) uv) {
    DD_REAL planar = sqrt(d.x * d.x + d.z * d.z);
    DD_REAL r = DD_ATAN2(planar, d.y) / halfFov;  // the angle from the zenith, stable everywhere
    if (r > 1.0 + DD_ROUNDING) return false;
    uv = planar > 0.0 ? DD_VEC2(r * d.x / planar, r * d.z / planar) : DD_VEC2(0.0, -r);
    return true;
}

// The solid angle per unit of normalized area at radius r: with θ = F r and du dv = r dr dφ,
// dΩ = sin θ dθ dφ = F sin(F r) / r du dv (F² at the centre).
DD_FUNC DD_REAL domeSolidAngleDensity(DD_REAL r, DD_REAL halfFov) {
    return r > 0.0 ? halfFov * sin(halfFov * r) / r : halfFov * halfFov;
}

// The circle's coverage of image point p with an optional smoothstep feather of `feather` pixels
// inside the rim: the domemaster's alpha.
DD_FUNC DD_REAL domeRimAlpha(DD_VEC2 p, DD_REAL size, DD_REAL feather) {
    DD_REAL half_ = 0.5 * size;
    DD_REAL dx = p.x - half_, dy = p.y - half_;
    DD_REAL distance_ = sqrt(dx * dx + dy * dy);
    if (distance_ > half_) return 0.0;
    if (feather <= 0.0) return 1.0;
    DD_REAL x = clamp((half_ - distance_) / feather, 0.0, 1.0);
    return x * x * (3.0 - 2.0 * x);
}
#endif
