#version 450
// The headless-GL smoke test: proves that compute shaders, SSBOs, 3D textures and #include work
// on the context (llvmpipe in CI). Each invocation writes values the test recomputes on the CPU.
#include "common/constants.glsl"

layout(local_size_x = 64) in;
layout(std430, binding = 0) readonly buffer Inputs { float inputs[]; };
layout(std430, binding = 1) writeonly buffer Outputs { vec4 outputs[]; };
layout(binding = 0) uniform sampler3D u_volume;
uniform uint u_count;
uniform float u_scale;

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= u_count) return;
    float x = inputs[i];
    // A trilinear fetch at the centre of texel (i mod 4, 0, 0) of a 4x2x2 texture returns it.
    float texel = texelFetch(u_volume, ivec3(int(i % 4u), 0, 0), 0).r;
    outputs[i] = vec4(u_scale * x, sqrt(x), INV_FOUR_PI * PI * 4.0 * x, texel);
}
