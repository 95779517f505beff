// GLSL helpers of the domemaster resampler. The mapping itself is shared with the CPU
// (fisheye/domemaster_mapping.glsl).
#include "fisheye/domemaster_mapping.glsl"

// Non-finite test on the bits (exponent all ones), which no compiler's fast-math can fold away.
bvec3 nonFinite(vec3 c) {
    uvec3 bits = floatBitsToUint(c) & uvec3(0x7f800000u);
    return equal(bits, uvec3(0x7f800000u));
}
