#version 450
// The machine's limit for `dustdome bench render`: the same rays and step count as march.comp,
// but one 3D-texture fetch and one add per step. The ratio of the real kernel's throughput to
// this one says how far the physics is from the memory/filtering bound.
//
// TABLE_FETCH 1: the floor of the paper's algorithm (paper 000 section 5), its two fetches per
// step and nothing else: the dust (RG32F, as a one-star pass packs it) and the bilinear RGBA32F
// scattering table at a data-dependent row, as march.comp reads them; no physics.
#ifndef TABLE_FETCH
#define TABLE_FETCH 0
#endif
layout(local_size_x = 8, local_size_y = 8) in;
layout(rgba32f, binding = 0) uniform writeonly image2D u_out;
layout(binding = 0) uniform sampler3D u_dust;
#if TABLE_FETCH
layout(binding = 1) uniform sampler2D u_table;
uniform float u_tableInvStep;  // as march.comp's tableCoordinate
uniform float u_tableLastRow;
uniform float u_tableInvRows;
uniform float u_voxelLength;
#endif
uniform mat3 u_rayBasis;
uniform ivec2 u_size;
uniform vec3 u_boxOrigin;
uniform vec3 u_boxSize;
uniform float u_step;
layout(std430, binding = 0) buffer Counter { uint samples; };

void main() {
    ivec2 pixel = ivec2(gl_GlobalInvocationID.xy);
    if (pixel.x >= u_size.x || pixel.y >= u_size.y) return;
    vec2 uv = 2.0 * (vec2(pixel) + 0.5) / vec2(u_size) - 1.0;
    vec3 d = normalize(u_rayBasis * vec3(uv, 1.0));
    vec3 inv = 1.0 / d;
    vec3 ta = u_boxOrigin * inv, tb = (u_boxOrigin + u_boxSize) * inv;
    vec3 lo = min(ta, tb), hi = max(ta, tb);
    float t0 = max(max(lo.x, lo.y), max(lo.z, 0.0)), t1 = min(min(hi.x, hi.y), hi.z);
    vec3 sum = vec3(0.0);
    int steps = t0 < t1 ? max(1, int(ceil((t1 - t0) / u_step))) : 0;
    float ds = (t1 - t0) / float(max(steps, 1));
    for (int i = 0; i < steps; ++i) {
        float t = t0 + (float(i) + 0.5) * ds;
#if TABLE_FETCH
        vec2 dust = textureLod(u_dust, (t * d - u_boxOrigin) / u_boxSize, 0.0).rg;
        // μ varies smoothly along a ray, the row with the sample's density.
        float row = (min(dust.r * u_voxelLength * u_tableInvStep, u_tableLastRow) + 0.5) * u_tableInvRows;
        sum += textureLod(u_table, vec2(fract(t), row), 0.0).rgb * dust.g;
#else
        sum.r += textureLod(u_dust, (t * d - u_boxOrigin) / u_boxSize, 0.0).r;
#endif
    }
    atomicAdd(samples, uint(steps));
    imageStore(u_out, pixel, vec4(sum, 1.0));
}
