#version 450
// The stars' point images on the GPU (render/gpu_point_images.h; docs/rendering.md "Stars"), the
// twin of star_image.cpp's pointImage: the same point-spread function (star_psf.glsl), the same
// footprints and per-point setup (PointSetup, worked out on the CPU), the same normalization by
// discrete sums over the footprint's pixels, in float. Five passes, chosen by STAR_PASS:
//   1 ROW_SUMS  one invocation per row of a footprint: ΣGΩ and ΣHΩ over the row's pixels;
//   2 WEIGHTS   one per point: the rows' sums in row order, then starPartWeights;
//   3 ROW_LOST  one per row of a footprint under a glare ceiling: the flux the shoulder takes
//               off the row's written pixels;
//   4 LOST      one per point: that flux, in row order, moved into the core;
//   5 DRAW      one work group per 8 x 8 tile of the image, one invocation per pixel: the
//               points whose written rectangle holds the pixel, in the points' order, added to
//               the frame's pixel (deterministic: each pixel is one invocation's, and it adds
//               the points in the order the CPU does).
// The pixels' directions come from the view's ray generator, pasted where this file includes
// render/rays.glsl (fisheye/domemaster_rays.glsl for a domemaster: the one definition of the
// fisheye, domemaster_mapping.glsl).
#include "render/star_psf.glsl"
#include "render/rays.glsl"

#if STAR_PASS == 5
layout(local_size_x = 8, local_size_y = 8) in;
#else
layout(local_size_x = 64) in;
#endif

// One point (GpuPointImages::upload; PointSetup's fields).
struct Star {
    vec4 target;  // xyz: the direction in the generator's basis frame; w: σ of the core
    vec4 flux;    // rgb: flux per channel; w: the brightest
    vec4 radii;   // core, glare and footprint radius; w: a cosine below the footprint's
    vec4 glare;   // x: the tail T; y: the ceiling M (0: none); z: starPartWeights' glareCap
    ivec4 box;    // the footprint's pixels, x0 y0 x1 y1
    ivec4 written;  // the pixels written (box ∩ the image)
    uvec4 rows;   // x: the point's first row task, y: its rows, z: its first ceiling row task
};

layout(std430, binding = 0) readonly buffer Stars { Star stars[]; };
// x: the core's weight (0: not drawn), y: the glare's, z: ΣGΩ.
layout(std430, binding = 1) buffer Weights { vec4 weights[]; };
// Row tasks: (point, row y); their sums (ROW_SUMS) and the ceiling's lost flux (ROW_LOST).
layout(std430, binding = 2) readonly buffer RowTasks { uvec2 rowTasks[]; };
layout(std430, binding = 3) buffer RowSums { vec2 rowSums[]; };
layout(std430, binding = 4) buffer RowLost { float rowLost[]; };
// Tiles: x, y its first pixel; z, w the first and count of its points in tileStars.
layout(std430, binding = 5) readonly buffer Tiles { uvec4 tiles[]; };
layout(std430, binding = 6) readonly buffer TileStars { uint tileStars[]; };
// The frame: row-major RGBA, top row first (the resampler's buffer).
layout(std430, binding = 7) buffer Frame { vec4 pixels[]; };

uniform ivec2 u_size;        // the view's width and height
uniform vec4 u_parameters;   // the ray generator's
uniform float u_pixelArea;   // a pixel's area in normalized units, (2 / W)(2 / H)
uniform uint u_count;        // tasks of this pass (points, rows or tiles)
uniform int u_premultiply;   // 1: the points' radiance times rayCoverage (the frame's alpha)

// The task of this invocation: dispatches are two-dimensional past 65535 groups.
uint taskIndex() {
    return (gl_WorkGroupID.y * gl_NumWorkGroups.x + gl_WorkGroupID.x) * 64u + gl_LocalInvocationIndex;
}

// The normalized point of pixel xy's centre (u right, v down).
vec2 pixelPoint(ivec2 xy) {
    return (vec2(xy) + 0.5) * (2.0 / vec2(u_size)) - 1.0;
}

// The angle between pixel xy's direction and point s's: false where the pixel has no direction
// (past where the mapping continues) or lies beyond the footprint's radius, as pointImage decides.
bool starAngle(Star s, ivec2 xy, out float theta) {
    theta = 0.0;
    vec3 d;
    if (!generateRayPastEdge(pixelPoint(xy), u_parameters, d)) return false;
    if (dot(d, s.target.xyz) <= s.radii.w) return false;  // cheap rejection first
    theta = starAngleFromChord(length(d - s.target.xyz));
    return theta < s.radii.z;
}

float coreShape(Star s, float theta) {
    return theta < s.radii.x ? starCoreShape(theta, s.target.w) : 0.0;
}
float haloShape(Star s, float theta) {
    return theta < s.radii.y ? starHaloShape(theta) : 0.0;
}
float pixelSolidAngle(ivec2 xy) {
    return raySolidAngleDensity(pixelPoint(xy), u_parameters) * u_pixelArea;
}
bool written(Star s, ivec2 xy) {
    return all(greaterThanEqual(xy, s.written.xy)) && all(lessThan(xy, s.written.zw)) &&
           rayAtPixel(xy, u_size);
}

void main() {
#if STAR_PASS == 1
    uint task = taskIndex();
    if (task >= u_count) return;
    Star s = stars[rowTasks[task].x];
    int y = int(rowTasks[task].y);
    float cs = 0.0, hs = 0.0;
    for (int x = s.box.x; x < s.box.z; ++x) {
        float theta;
        if (!starAngle(s, ivec2(x, y), theta)) continue;
        float omega = pixelSolidAngle(ivec2(x, y));
        cs += coreShape(s, theta) * omega;
        hs += haloShape(s, theta) * omega;
    }
    rowSums[task] = vec2(cs, hs);
#elif STAR_PASS == 2
    uint i = taskIndex();
    if (i >= u_count) return;
    Star s = stars[i];
    float cs = 0.0, hs = 0.0;
    for (uint r = 0u; r < s.rows.y; ++r) {
        vec2 sums = rowSums[s.rows.x + r];
        cs += sums.x;
        hs += sums.y;
    }
    weights[i] = vec4(starPartWeights(cs, hs, s.glare.x, s.glare.z), cs, 0.0);
#elif STAR_PASS == 3
    uint task = taskIndex();
    if (task >= u_count) return;
    uint i = rowTasks[task].x;
    Star s = stars[i];
    int y = int(rowTasks[task].y);
    vec4 w = weights[i];
    float lost = 0.0;
    if (w.x > 0.0)
        for (int x = s.written.x; x < s.written.z; ++x) {
            float theta;
            if (!written(s, ivec2(x, y)) || !starAngle(s, ivec2(x, y), theta)) continue;
            float glare = w.y * haloShape(s, theta);
            float shoulder = starGlareShoulder(glare * s.flux.w, s.glare.y);
            lost += (1.0 - shoulder) * glare * pixelSolidAngle(ivec2(x, y));
        }
    rowLost[task] = lost;
#elif STAR_PASS == 4
    uint i = taskIndex();
    if (i >= u_count) return;
    Star s = stars[i];
    vec4 w = weights[i];
    if (!(s.glare.y > 0.0) || !(w.x > 0.0)) return;
    float lost = 0.0;
    // The written rows, from the first: pass 3's tasks for this point.
    for (int r = 0; r < s.written.w - s.written.y; ++r) lost += rowLost[s.rows.z + uint(r)];
    weights[i].x = w.x + lost / w.z;
#else
    uint t = gl_WorkGroupID.y * gl_NumWorkGroups.x + gl_WorkGroupID.x;
    if (t >= u_count) return;
    uvec4 tile = tiles[t];
    ivec2 xy = ivec2(tile.xy) + ivec2(gl_LocalInvocationID.xy);
    if (xy.x >= u_size.x || xy.y >= u_size.y || !rayAtPixel(xy, u_size)) return;
    float alpha = u_premultiply != 0 ? rayCoverage(xy, u_size, u_parameters) : 1.0;
    vec4 value = pixels[xy.y * u_size.x + xy.x];
    for (uint k = 0u; k < tile.w; ++k) {
        uint i = tileStars[tile.z + k];
        Star s = stars[i];
        if (any(lessThan(xy, s.written.xy)) || any(greaterThanEqual(xy, s.written.zw))) continue;
        vec4 w = weights[i];
        float theta;
        if (!(w.x > 0.0) || !starAngle(s, xy, theta)) continue;
        float glare = w.y * haloShape(s, theta);
        float shoulder = s.glare.y > 0.0 ? starGlareShoulder(glare * s.flux.w, s.glare.y) : 1.0;
        float p = w.x * coreShape(s, theta) + shoulder * glare;
        value.rgb += alpha * (s.flux.rgb * p);
    }
    pixels[xy.y * u_size.x + xy.x] = value;
#endif
}
