#version 450
// The stars' point images on the GPU (render/gpu_point_images.h; docs/rendering.md "Stars"), the
// twin of star_image.cpp's pointImage: the same point-spread function (star_psf.glsl), the same
// footprints and per-point setup (PointSetup, worked out on the CPU), the same normalization by
// discrete sums over the footprint's pixels, in float. Five passes, chosen by STAR_PASS:
//   1 ROW_SUMS  one invocation per row of a footprint: each pixel's shapes G and H (kept in
//               `shapes` for the passes below, so that the point-spread function is evaluated
//               once per pixel of a footprint), and ΣGΩ and ΣHΩ over the row;
//   2 WEIGHTS   one per point: the rows' sums in row order, then starPartWeights;
//   3 ROW_LOST  one per written row of a footprint under a glare ceiling: the flux the
//               shoulder takes off the row's written pixels;
//   4 LOST      one per point: that flux, in row order, moved into the core;
//   5 DRAW      one invocation per row segment of SEGMENT_WIDTH pixels: the points whose
//               written rectangle meets it, in the points' order, added to its pixels
//               (deterministic: each pixel is one invocation's, and it adds the points in the
//               order the CPU does).
// The pixels' directions come from the view's ray generator, pasted where this file includes
// render/rays.glsl (fisheye/domemaster_rays.glsl for a domemaster: the one definition of the
// fisheye, domemaster_mapping.glsl).
#include "render/star_psf.glsl"
#include "render/rays.glsl"

layout(local_size_x = 64) in;

// One point: its PointSetup as GpuPointImages::add packs it (gpu_point_images.cpp's GpuStar).
struct Star {
    vec4 target;  // xyz: the direction in the generator's basis frame; w: σ of the core
    vec4 flux;    // rgb: flux per channel; w: the brightest
    vec4 radii;   // core, glare and footprint radius; w: a cosine below the footprint's
    vec4 glare;   // x: the tail T; y: the ceiling M (0: none); z: starPartWeights' glareCap
    ivec4 box;    // the footprint's pixels, x0 y0 x1 y1
    ivec4 written;  // the pixels written (box ∩ the image)
    uvec4 rows;   // x: the point's first row task, y: its rows, z: its first ceiling row task,
                  // w: its first entry in `shapes` (the box's pixels, row-major)
};

layout(std430, binding = 0) readonly buffer Stars { Star stars[]; };
// x: the core's weight (0: not drawn), y: the glare's, z: ΣGΩ.
layout(std430, binding = 1) buffer Weights { vec4 weights[]; };
// Row tasks: (point, row y), and their results: ΣGΩ and ΣHΩ (ROW_SUMS), or in x the ceiling's
// lost flux (ROW_LOST; the caller binds other buffers here for passes 3 and 4). Bindings 0-7
// only: GL 4.5's least GL_MAX_SHADER_STORAGE_BUFFER_BINDINGS is 8.
layout(std430, binding = 2) readonly buffer RowTasks { uvec2 rowTasks[]; };
layout(std430, binding = 3) buffer RowSums { vec2 rowSums[]; };
// Row segments of SEGMENT_WIDTH pixels: x, y the first pixel; z, w the first and count of its
// points in segmentStars.
layout(std430, binding = 5) readonly buffer Segments { uvec4 segments[]; };
layout(std430, binding = 6) readonly buffer SegmentStars { uint segmentStars[]; };
// The frame: row-major RGBA, top row first (the resampler's buffer).
layout(std430, binding = 7) buffer Frame { vec4 pixels[]; };
// G and H at each pixel of each footprint's box (0 where the pixel is past the footprint).
layout(std430, binding = 4) buffer Shapes { vec2 shapes[]; };

uniform ivec2 u_size;        // the view's width and height
uniform vec4 u_parameters;   // the ray generator's
uniform float u_pixelArea;   // a pixel's area in normalized units, (2 / W)(2 / H)
uniform uint u_count;        // tasks of this pass (points, rows or row segments)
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

// G and H at angle θ, 0 past each part's radius.
float coreShape(Star s, float theta) {
    return theta < s.radii.x ? starCoreShape(theta, s.target.w) : 0.0;
}
float haloShape(Star s, float theta) {
    return theta < s.radii.y ? starHaloShape(theta) : 0.0;
}
float pixelSolidAngle(ivec2 xy) {
    return raySolidAngleDensity(pixelPoint(xy), u_parameters) * u_pixelArea;
}
// Where pixel xy of point s's box keeps its shapes.
uint shapeIndex(Star s, ivec2 xy) {
    return s.rows.w + uint((xy.y - s.box.y) * (s.box.z - s.box.x) + (xy.x - s.box.x));
}

void main() {
#if STAR_PASS == 1
    uint task = taskIndex();
    if (task >= u_count) return;
    Star s = stars[rowTasks[task].x];
    int y = int(rowTasks[task].y);
    uint k = s.rows.w + uint((y - s.box.y) * (s.box.z - s.box.x));
    float cs = 0.0, hs = 0.0;
    for (int x = s.box.x; x < s.box.z; ++x, ++k) {
        float theta;
        if (!starAngle(s, ivec2(x, y), theta)) {
            shapes[k] = vec2(0.0);
            continue;
        }
        float omega = pixelSolidAngle(ivec2(x, y));
        vec2 gh = vec2(coreShape(s, theta), haloShape(s, theta));
        shapes[k] = gh;
        cs += gh.x * omega;
        hs += gh.y * omega;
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
            if (!rayAtPixel(ivec2(x, y), u_size)) continue;
            float glare = w.y * shapes[shapeIndex(s, ivec2(x, y))].y;
            float shoulder = starGlareShoulder(glare * s.flux.w, s.glare.y);
            lost += (1.0 - shoulder) * glare * pixelSolidAngle(ivec2(x, y));
        }
    rowSums[task] = vec2(lost, 0.0);
#elif STAR_PASS == 4
    uint i = taskIndex();
    if (i >= u_count) return;
    Star s = stars[i];
    vec4 w = weights[i];
    if (!(s.glare.y > 0.0) || !(w.x > 0.0)) return;
    float lost = 0.0;
    // The written rows, from the first: pass 3's tasks for this point.
    for (int r = 0; r < s.written.w - s.written.y; ++r) lost += rowSums[s.rows.z + uint(r)].x;
    weights[i].x = w.x + lost / w.z;
#else
    // One invocation per row segment: its pixels are this invocation's alone, so it adds each
    // point's image to them in the points' order with no race. (Segments rather than one
    // invocation per pixel: on llvmpipe an invocation has a cost of its own, about 40 ns
    // measured, more than a sparse pixel's work.)
    uint t = taskIndex();
    if (t >= u_count) return;
    uvec4 segment = segments[t];
    int y = int(segment.y), x0 = int(segment.x), x1 = min(x0 + SEGMENT_WIDTH, u_size.x);
    for (uint k = 0u; k < segment.w; ++k) {
        uint i = segmentStars[segment.z + k];
        Star s = stars[i];
        vec4 w = weights[i];
        if (!(w.x > 0.0)) continue;
        for (int x = max(x0, s.written.x); x < min(x1, s.written.z); ++x) {
            ivec2 xy = ivec2(x, y);
            if (!rayAtPixel(xy, u_size)) continue;
            vec2 gh = shapes[shapeIndex(s, xy)];
            float glare = w.y * gh.y;
            float shoulder = s.glare.y > 0.0 ? starGlareShoulder(glare * s.flux.w, s.glare.y) : 1.0;
            float p = w.x * gh.x + shoulder * glare;
            float alpha = u_premultiply != 0 ? rayCoverage(xy, u_size, u_parameters) : 1.0;
            pixels[y * u_size.x + x].rgb += alpha * (s.flux.rgb * p);
        }
    }
#endif
}
