#version 450
// The stars' point images on the GPU (render/gpu_point_images.h; docs/rendering.md "Stars"), the
// twin of star_image.cpp's pointImage: the same point-spread function (star_psf.glsl), the same
// footprints and per-point setup (PointSetup, worked out on the CPU), the same normalization by
// discrete sums over the footprint's pixels, in float. Five passes, chosen by STAR_PASS:
//   1 ROW_SUMS  one invocation per row of a footprint: each pixel's shapes G and H (kept in
//               `shapes` for the passes below, so that the point-spread function is evaluated
//               once per pixel of a footprint), ΣGΩ and ΣHΩ over the row, and the row's pixels
//               from the first to the last where G or H is not 0 (the passes below add
//               nothing elsewhere: the box's corners, some 40% of a small footprint's pixels);
//   2 WEIGHTS   one per point: the rows' sums in row order, then starPartWeights;
//   3 ROW_LOST  one per written row of a footprint under a glare ceiling: the flux the
//               shoulder takes off the row's written pixels;
//   4 LOST      one per point: that flux, in row order, moved into the core;
//   5 DRAW      one invocation per written row of a point, dispatched a layer of points at a
//               time: within a layer no two points write one pixel, and the layers come in
//               order, so each pixel adds its points in the order the CPU does (deterministic;
//               GpuPointImages::add makes the layers).
// The pixels' directions come from the view's ray generator, pasted where this file includes
// render/rays.glsl (fisheye/domemaster_rays.glsl for a domemaster: the one definition of the
// fisheye, domemaster_mapping.glsl); a linear view's (LINEAR_VIEW: perspective images, cube
// faces) from render/rays.glsl and render/linear_point_rays.glsl.
#include "render/star_psf.glsl"
#include "render/rays.glsl"
#ifdef LINEAR_VIEW
#include "render/linear_point_rays.glsl"
#endif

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
// Row tasks: (point, row y) (DRAW's: the written rows of a layer's points), and their results: ΣGΩ and ΣHΩ (ROW_SUMS), or in x the ceiling's
// lost flux (ROW_LOST; the caller binds other buffers here for passes 3 and 4). Bindings 0-7
// only: GL 4.5's least GL_MAX_SHADER_STORAGE_BUFFER_BINDINGS is 8.
layout(std430, binding = 2) readonly buffer RowTasks { uvec2 rowTasks[]; };
layout(std430, binding = 3) buffer RowSums { vec2 rowSums[]; };
// The frame: row-major, top row first, u_channels floats per pixel (RGBA: the resampler's buffer;
// RGB: a ray-cast view's image), its rows from u_firstRow on.
layout(std430, binding = 7) buffer Frame { float pixels[]; };
// The same buffer as RGBA pixels (bound twice): a 4-channel frame's pixel read and written as one
// vec4 (its alpha plus 0, unchanged), which llvmpipe does faster than three floats (DRAW about
// 10% shorter, 4K, 40,000 stars, sky.exposure 6).
layout(std430, binding = 6) buffer FrameRgba { vec4 rgbaPixels[]; };
// G and H at each pixel of each footprint's box (0 where the pixel is past the footprint).
layout(std430, binding = 4) buffer Shapes { vec2 shapes[]; };
// Per row task of ROW_SUMS: the pixels [x, y) of the row where G or H is not 0 (x ≥ y: none).
layout(std430, binding = 5) buffer RowExtents { ivec2 rowExtents[]; };

uniform ivec2 u_size;        // the view's width and height
uniform vec4 u_parameters;   // the ray generator's
uniform float u_pixelArea;   // a pixel's area in normalized units, (2 / W)(2 / H)
uniform uint u_count;        // tasks of this pass (points or rows)
uniform uint u_first;        // the first of them (DRAW: the layer's first row task)
uniform int u_premultiply;   // 1: the points' radiance times rayCoverage (the frame's alpha)
uniform int u_channels;      // the frame's floats per pixel (its first three are R, G, B)
uniform int u_firstRow;      // the view's row that the frame's first row holds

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

// The pixels of row y of point s that are written and where its shapes are not 0 (ROW_SUMS'
// extent, within the written rectangle): adding 0 elsewhere would change no pixel.
ivec2 drawnPixels(Star s, int y) {
    ivec2 extent = rowExtents[s.rows.x + uint(y - s.box.y)];
    return ivec2(max(s.written.x, extent.x), min(s.written.z, extent.y));
}

void main() {
#if STAR_PASS == 1
    uint task = taskIndex();
    if (task >= u_count) return;
    // The fields this pass uses, loaded alone (as DRAW does: llvmpipe loads each field per lane).
    uint i = rowTasks[task].x;
    Star s;
    s.target = stars[i].target;
    s.radii = stars[i].radii;
    s.box = stars[i].box;
    s.rows = stars[i].rows;
    int y = int(rowTasks[task].y);
    uint k = s.rows.w + uint((y - s.box.y) * (s.box.z - s.box.x));
    float cs = 0.0, hs = 0.0;
    ivec2 extent = ivec2(s.box.z, s.box.x);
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
        if (gh != vec2(0.0)) extent = ivec2(min(extent.x, x), x + 1);
    }
    rowSums[task] = vec2(cs, hs);
    rowExtents[task] = extent;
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
    ivec2 drawn = drawnPixels(s, y);
    if (w.x > 0.0)
        for (int x = drawn.x; x < drawn.y; ++x) {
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
    // One invocation per written row of a point of this layer: no other invocation of the
    // dispatch writes its pixels, and the earlier layers' points are in already.
    uint task = taskIndex();
    if (task >= u_count) return;
    uvec2 rowTask = rowTasks[u_first + task];
    uint i = rowTask.x;
    vec4 w = weights[i];
    if (!(w.x > 0.0)) return;
    int y = int(rowTask.y);
    vec4 flux = stars[i].flux;
    float ceiling = stars[i].glare.y;
    ivec4 box = stars[i].box;
    uvec4 rows = stars[i].rows;
    ivec2 extent = rowExtents[rows.x + uint(y - box.y)];
    int x0 = max(stars[i].written.x, extent.x), x1 = min(stars[i].written.z, extent.y);
    uint shape = rows.w + uint((y - box.y) * (box.z - box.x) - box.x);
    uint k = (uint(y - u_firstRow) * uint(u_size.x) + uint(x0)) * uint(u_channels);
    for (int x = x0; x < x1; ++x, k += uint(u_channels)) {
        ivec2 xy = ivec2(x, y);
        if (!rayAtPixel(xy, u_size)) continue;
        vec2 gh = shapes[shape + uint(x)];
        float glare = w.y * gh.y;
        float shoulder = ceiling > 0.0 ? starGlareShoulder(glare * flux.w, ceiling) : 1.0;
        float p = w.x * gh.x + shoulder * glare;
        float alpha = u_premultiply != 0 ? rayCoverage(xy, u_size, u_parameters) : 1.0;
        vec3 add = alpha * (flux.rgb * p);
        if (u_channels == 4) {
            rgbaPixels[k >> 2] += vec4(add, 0.0);
        } else {
            pixels[k] += add.r;
            pixels[k + 1u] += add.g;
            pixels[k + 2u] += add.b;
        }
    }
#endif
}
