// The domemaster mapping in GLSL, in float: the same conventions as the CPU reference
// (fisheye/include/dustdome/fisheye/domemaster.h, DESIGN.md "Conventions"), written out again
// rather than shared, because the CPU path (double precision) is the truth that
// fisheye/tests/gpu_resample_test.cpp compares this against pixel by pixel.
//
// Image coordinates: (0,0) is the frame's top-left corner, (size,size) its bottom-right.
// Dome space: x to the viewer's right, y to the zenith, -z to the front (bottom of the image).

// The dome-space unit direction at image point p; false outside the circle.
// Equidistant: θ = r · FOV/2 with r the distance from the centre in units of the radius.
bool imageToDome(vec2 p, float size, float halfFovRadians, out vec3 dir) {
    float half_ = 0.5 * size;
    float u = (p.x - half_) / half_;
    float v = (half_ - p.y) / half_;
    float r = sqrt(u * u + v * v);
    if (r > 1.0) return false;
    if (r == 0.0) {
        dir = vec3(0.0, 1.0, 0.0);
        return true;
    }
    float theta = r * halfFovRadians;
    float s = sin(theta);
    dir = vec3(s * u / r, cos(theta), s * v / r);
    return true;
}

// Coverage by the circle with an optional smoothstep feather of `feather` pixels inside the rim.
float rimAlpha(vec2 p, float size, float feather) {
    float half_ = 0.5 * size;
    float distance_ = length(p - vec2(half_));
    if (distance_ > half_) return 0.0;
    if (feather <= 0.0) return 1.0;
    float x = clamp((half_ - distance_) / feather, 0.0, 1.0);
    return x * x * (3.0 - 2.0 * x);
}

// Non-finite test on the bits (exponent all ones), which no compiler's fast-math can fold away.
bvec3 nonFinite(vec3 c) {
    uvec3 bits = floatBitsToUint(c) & uvec3(0x7f800000u);
    return equal(bits, uvec3(0x7f800000u));
}
