#version 450
// The machine's limit for `dustdome bench render`: the same rays and step count as march.comp,
// but one 3D-texture fetch and one add per step. The ratio of the real kernel's throughput to
// this one says how far the physics is from the memory/filtering bound.
layout(local_size_x = 8, local_size_y = 8) in;
layout(rgba32f, binding = 0) uniform writeonly image2D u_out;
layout(binding = 0) uniform sampler3D u_dust;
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
    float sum = 0.0;
    int steps = t0 < t1 ? max(1, int(ceil((t1 - t0) / u_step))) : 0;
    float ds = (t1 - t0) / float(max(steps, 1));
    for (int i = 0; i < steps; ++i)
        sum += textureLod(u_dust, ((t0 + (float(i) + 0.5) * ds) * d - u_boxOrigin) / u_boxSize, 0.0).r;
    atomicAdd(samples, uint(steps));
    imageStore(u_out, pixel, vec4(sum));
}
