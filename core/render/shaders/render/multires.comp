#version 450
// Paper 000 section 4.2, Fig. 6, on the GPU: one step of cpu_renderer.cpp's combineMultires, its
// twin, with the same float operations in the same order (`precise`: no fused multiply-adds),
// so that the frame's cube faces are combined where they were marched (issue 19 item 5).
//
// The level images are the march's textures of their regions (texel (0, 0) at the rectangle's
// corner, zero outside it, as the CPU's images of the whole level are outside the region).
// With D_{j+1} the previous step's output (none for the coarsest level):
//   u_final == 0: D_j = max(0, I_j − down(I_{j−1})) + up(D_{j+1})   over u_outRect of level j
//   u_final == 1: I_0 + up(D_1)                                      over u_outRect of level 0
// down: the 2x2 box to ceil(W/2) x ceil(H/2), a missing column or row at an odd edge repeated;
// up: bilinear, texel centres aligned (coarse texel i covers fine 2i, 2i+1), clamped at the edge.
layout(local_size_x = 8, local_size_y = 8) in;
layout(rgba32f, binding = 2) uniform readonly image2D u_level;    // I_j (I_0 when final)
layout(rgba32f, binding = 3) uniform readonly image2D u_finer;    // I_{j−1} (not when final)
layout(rgba32f, binding = 4) uniform readonly image2D u_coarser;  // D_{j+1}
layout(rgba32f, binding = 5) uniform writeonly image2D u_out;     // D_j, or the result

uniform ivec2 u_size;          // level j's image
uniform ivec4 u_levelRect;     // x0, y0, x1, y1 of u_level in level j
uniform ivec2 u_finerSize;     // level j−1's image
uniform ivec4 u_finerRect;     // of u_finer in level j−1
uniform ivec2 u_coarserSize;   // level j+1's image
uniform ivec4 u_coarserRect;   // of u_coarser in level j+1; empty: no D_{j+1}
uniform ivec4 u_outRect;       // of u_out in level j
uniform int u_final;

bool inside(ivec4 r, ivec2 p) { return p.x >= r.x && p.y >= r.y && p.x < r.z && p.y < r.w; }

vec3 fetchLevel(ivec2 p) { return inside(u_levelRect, p) ? imageLoad(u_level, p - u_levelRect.xy).rgb : vec3(0.0); }
vec3 fetchFiner(ivec2 p) { return inside(u_finerRect, p) ? imageLoad(u_finer, p - u_finerRect.xy).rgb : vec3(0.0); }
vec3 fetchCoarser(ivec2 p) {
    return inside(u_coarserRect, p) ? imageLoad(u_coarser, p - u_coarserRect.xy).rgb : vec3(0.0);
}

void main() {
    ivec2 p = u_outRect.xy + ivec2(gl_GlobalInvocationID.xy);
    if (p.x >= u_outRect.z || p.y >= u_outRect.w) return;
    precise vec3 value;
    if (u_final == 0) {
        // Ī_j = down(I_{j−1}): the sum in the CPU's order (dy outer, dx inner), then a quarter.
        precise vec3 s = vec3(0.0);
        for (int dy = 0; dy < 2; ++dy)
            for (int dx = 0; dx < 2; ++dx)
                s += fetchFiner(min(2 * p + ivec2(dx, dy), u_finerSize - 1));
        // ΔI_j = max(0, I_j − Ī_j): multiple scattering only adds light (paper 000 §4.2).
        value = max(vec3(0.0), fetchLevel(p) - 0.25 * s);
    } else {
        value = fetchLevel(p);
    }
    if (u_coarserRect.x < u_coarserRect.z && u_coarserRect.y < u_coarserRect.w) {
        // up(D_{j+1}) at p.
        vec2 f = clamp((vec2(p) + 0.5) / 2.0 - 0.5, vec2(0.0), vec2(u_coarserSize - 1));
        ivec2 p0 = ivec2(f);
        ivec2 p1 = min(p0 + 1, u_coarserSize - 1);
        precise vec2 w = f - vec2(p0);
        precise vec3 top = fetchCoarser(p0) * (1.0 - w.x) + fetchCoarser(ivec2(p1.x, p0.y)) * w.x;
        precise vec3 bottom = fetchCoarser(ivec2(p0.x, p1.y)) * (1.0 - w.x) + fetchCoarser(p1) * w.x;
        value += top * (1.0 - w.y) + bottom * w.y;
    }
    imageStore(u_out, p - u_outRect.xy, vec4(value, 1.0));
}
