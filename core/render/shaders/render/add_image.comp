#version 450
// One star pass's radiance added into the passes' sum (gpu_renderer.cpp, GpuRenderer::march):
// more stars than a pass holds are summed pass by pass (superposition), on the GPU so that the
// frame's cube faces stay there (issue 19 item 5). The same float additions in the same order
// as the CPU's sum before it.
layout(local_size_x = 8, local_size_y = 8) in;
layout(rgba32f, binding = 2) uniform readonly image2D u_pass;
layout(rgba32f, binding = 3) uniform image2D u_sum;
uniform ivec2 u_size;

void main() {
    ivec2 texel = ivec2(gl_GlobalInvocationID.xy);
    if (texel.x >= u_size.x || texel.y >= u_size.y) return;
    vec4 sum = imageLoad(u_sum, texel);
    imageStore(u_sum, texel, vec4(sum.rgb + imageLoad(u_pass, texel).rgb, sum.a));
}
