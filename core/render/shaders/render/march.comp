#version 450
// The GPU ray-caster (paper 000 section 5; DESIGN.md "Physics notes"). One invocation per pixel:
// front-to-back through the dust box. Mirrors src/cpu_renderer.cpp (the reference).
// World positions are relative to the camera (the CPU subtracts in double precision), so
// coordinates far from the origin keep float precision near the camera.
//
// Two ways of evaluating the single-scattered source (DESIGN.md "Where the model is evaluated"):
// EXACT_SOURCE 1, per sample: the dust depth, each star's depth-to-voxel and the scattering table
// at the scattering angle; EXACT_SOURCE 0, the lit volume (bake.comp): σ and the source at the
// voxel centres for this camera position, one fetch per sample whatever the number of stars.
// Where the bake interpolates badly, the exact program marches instead: rays that pass within
// k_litStarZoneVoxels of a star of the pass, the whole ray, and every ray's samples within
// k_litCameraZoneVoxels of the camera. With u_zoneSplit the exact program does those first (2),
// leaving each other ray's radiance and depth at the end of its camera zone in the output images,
// and the lit program (1) continues those rays from there and leaves the zones' rays alone, so
// that neither program carries the other's code (on llvmpipe every branch of a kernel costs,
// taken or not). Per channel depths
// from the extinction ratios; τ_opt = τ_sct / a.
//
// Program variants (gpu_renderer.cpp compiles one per combination): NUM_STARS, 0 to 8, the stars
// of this pass, HAS_EMISSION, 0 or 1, HAS_MULTIPLE (the object-space multiple scattering in the
// first pass, render/multiple_scattering.h; like the stars' light it is zero where there is no
// dust, so empty-space skipping stays): 0 none or the lit volume's (baked into it, the lit
// program), 1 its source per sample from the moments (the exact source without a lit volume, the
// bake's reference, and the exact zones' program beside a lit volume: the lit volume keeps no
// copy of its multiply scattered part alone, docs/rendering.md "The lit volume"), and
// EXACT_SOURCE. With these
// constant, every star's code and texture are fixed at compile time: on llvmpipe a runtime star loop and a sampler chosen by a
// runtime index (an if-chain over eight samplers) ran 5-10 times slower (docs/performance.md
// "Render").
#include "common/constants.glsl"
#include "render/march_shared.glsl"
// The view's rays: linear (perspective, cube faces) unless the view's RayGenerator pastes its own
// file here (render/view.h; the domemaster's is fisheye/domemaster_rays.glsl).
#include "render/rays.glsl"

#ifndef NUM_STARS
#error "NUM_STARS must be defined (0 to 8)"
#endif
#ifndef HAS_EMISSION
#error "HAS_EMISSION must be defined (0 or 1)"
#endif
#ifndef EXACT_SOURCE
#error "EXACT_SOURCE must be defined (0 or 1)"
#endif
#ifndef HAS_MULTIPLE
#error "HAS_MULTIPLE must be defined (0 or 1)"
#endif
#include "render/star_light.glsl"

layout(local_size_x = 8, local_size_y = 8) in;
layout(rgba32f, binding = 0) uniform image2D u_out;  // the region's pixels
// The transmittance along each ray, for compositing the background after multires. Between the
// exact program and the lit one (u_zoneSplit) it carries the ray's depth in alpha (main()).
layout(rgba32f, binding = 1) uniform image2D u_transmittanceOut;

// r: V-band τ_sct per pc of the dust; g, b, a: the V-band depth star → voxel of stars 0, 1, 2 of
// the pass. One trilinear fetch gives a sample's dust and its first three stars' depths.
layout(binding = 0) uniform sampler3D u_dustDepth;
layout(binding = 1) uniform sampler3D u_emission;   // RGB radiance per pc
// The densest voxel of each block's 3³ block neighbourhood (nearest).
layout(binding = 3) uniform sampler3D u_occupancy;
layout(binding = 4) uniform sampler3D u_depths1;    // r, g, b, a: stars 3, 4, 5, 6
layout(binding = 5) uniform sampler3D u_depths2;    // r: star 7
// The lit volume of this level and pass: rgb log Ĵ' − u_logScale, a σ (bake.comp).
layout(binding = 6) uniform sampler3D u_lit;
#if HAS_MULTIPLE
// The multiple scattering's moments (multiple_scattering.h), units 7-9.
#include "render/multiple_source.glsl"
#endif

uniform mat3 u_rayBasis;        // direction = u_rayBasis * generateRay(u, v)
uniform vec4 u_rayParameters;   // the ray generator's (RayGenerator::shaderParameters)
uniform ivec2 u_size;           // image size at this level
uniform ivec4 u_region;         // x0, y0, x1, y1
uniform vec3 u_boxOrigin;       // camera-relative
uniform vec3 u_boxSize;
uniform float u_voxelLength;    // geometric-mean edge (pc)
uniform vec3 u_blockSize;       // occupancy block edge (pc), per axis
uniform float u_minBlockEdge;   // the smallest of them
uniform float u_step;           // march step (pc)
uniform float u_invAlbedo;      // 1 / max(a, k_minAlbedo)
uniform vec3 u_k;               // extinction ratios R, G, B
uniform vec3 u_interstellar;    // per-channel optical depth before the nebula
uniform vec3 u_emissionScale;   // strength times tint
// The depth D beyond which every channel's transmittance exp(−k_c D / a − τ_interstellar,c) is
// below u_minTransmittance.
uniform float u_terminationDepth;
uniform float u_logScale;        // Ĵ' = exp(lit.rgb + u_logScale) (bake.comp)
uniform vec3 u_saturation;       // β k_c l: the table's saturation per unit σ (litSaturation)
uniform int u_zoneSplit;         // 0: every pixel; 1 (lit): all but the zones' rays; 2 (exact): only them
uniform float u_starZone;        // k_litStarZoneVoxels · l, pc
uniform int u_zoneStars;         // the pass's stars (u_starPos) whose zones count
uniform float u_cameraZone;      // k_litCameraZoneVoxels · l, pc: the exact program's part of every ray
uniform int u_jitter;            // jittersLevel: each pixel's steps shifted by rayJitter (main())

// The ray's step count and its steps' shift, (j − 1/2) ds for the pixel's jitter j (0 without):
// set once per ray in main() for marchSample's end steps (jitteredStepLength).
int g_steps;
float g_shift;

// The box's entry and exit along the ray (slab method); t0 >= 0 (the camera may be inside).
// A direction component of exactly zero (a ray along a face) would give 0 · ∞ = NaN: that slab
// bounds nothing if the camera lies in it, faces included (as the CPU reference), else it misses.
bool clipBox(vec3 d, out float t0, out float t1) {
    bvec3 parallel = equal(d, vec3(0.0));
    vec3 inv = 1.0 / mix(d, vec3(1.0), parallel);
    vec3 ta = u_boxOrigin * inv;
    vec3 tb = (u_boxOrigin + u_boxSize) * inv;
    vec3 lo = mix(min(ta, tb), vec3(-3.0e38), parallel), hi = mix(max(ta, tb), vec3(3.0e38), parallel);
    // 1 where the camera (the origin) lies in the slab, faces included.
    vec3 inSlab = step(u_boxOrigin, vec3(0.0)) * step(vec3(0.0), u_boxOrigin + u_boxSize);
    if (dot(vec3(parallel), 1.0 - inSlab) > 0.0) return false;
    t0 = max(max(lo.x, lo.y), max(lo.z, 0.0));
    t1 = min(min(hi.x, hi.y), hi.z);
    return t0 < t1;
}

// One sample of the march, number i of the ray's steps (t = t0 + (i + 1/2) ds along the unit
// direction d, t0 the start of the ray's steps, main()): its emission and scattered light added to
// radiance, its dust to depth.
// nearStar: a sample that may lie within starStepSubsamples' near distance of a star of the pass
// (nearStarSteps), whose light is integrated over the step; the others take the point value.
void marchSample(int i, float t0, float ds, vec3 d, float R, vec3 invBox, vec3 kOverA, bool nearStar,
                 inout vec3 radiance, inout float depth) {
    float t = t0 + (float(i) + 0.5) * ds;
    vec3 x = d * t;
    vec3 uvw = (x - u_boxOrigin) * invBox;  // voxel centres at texel centres
    // This step's length: ds, but the first and last with the pixel's shift, so that the steps
    // cover the ray from its entry to its exit (march_shared.glsl; as the CPU reference).
    float len = jitteredStepLength(i, g_steps, ds, g_shift);
#if EXACT_SOURCE
    vec4 dustDepth = textureLod(u_dustDepth, uvw, 0.0);
    float sigma = u_densityScale * dustDepth.r;
#else
    vec4 lit = textureLod(u_lit, uvw, 0.0);
    float sigma = lit.a;  // density scale included
#endif
#if HAS_EMISSION || HAS_MULTIPLE
    vec3 emitted = vec3(0.0);
#if HAS_EMISSION
    emitted += u_emissionScale * textureLod(u_emission, uvw, 0.0).rgb;
#endif
#if HAS_MULTIPLE
    // The light scattered more than once: a source like the emission's, σ_sct,c = k_c σ times
    // the moments' source toward the camera (multiple_source.glsl; as the CPU reference). Only
    // the exact program adds it per sample (the exact source, and the exact zones beside a lit
    // volume): the lit volume holds it (bake.comp), so the lit program is compiled without it and
    // the zones' samples get it here, once.
    emitted += u_k * sigma * multipleSource(x, -d);
#endif
    vec3 kappa = kOverA * sigma;
    vec3 transmittance = exp(-(kOverA * depth + u_interstellar));
    // Emission constant over the step, integrated exactly (march_shared.glsl).
    vec3 weight = vec3(emissionStepWeight(kappa.r, len), emissionStepWeight(kappa.g, len),
                       emissionStepWeight(kappa.b, len));
    radiance += transmittance * emitted * weight;
#endif
#if NUM_STARS > 0
    if (sigma > 0.0) {
        // Scattered light is dimmed by the dust in front of the voxel sphere only: the depth at
        // t − R, never below the entry's (march_shared.glsl sampleFrontSpan; as the CPU reference).
        float frontDepth = max(0.0, depth - sigma * sampleFrontSpan(i, ds, g_shift, R));
#if EXACT_SOURCE
        vec4 depths1 = vec4(0.0);
        float depths2 = 0.0;
#if NUM_STARS > 3
        depths1 = textureLod(u_depths1, uvw, 0.0);
#endif
#if NUM_STARS > 7
        depths2 = textureLod(u_depths2, uvw, 0.0).r;
#endif
        // The table row of this sample's V-band voxel depth τ_V = σ l, shared by every star and
        // channel; beyond the last row every channel is saturated. The front transmittance
        // inside each star's exp (one per channel).
        // The star's 1/r² and μ integrated over the step near the star (star_light.glsl).
        // Beyond the near distance the step's integral is the point value (starStepSubsamples), so
        // the far samples take it without the near path's code (ds 0). A jittered ray's first and
        // last steps take their own length, centred on the sample (their ends differ by the shift:
        // an approximation only where a star lies within a ray's end step).
        vec3 scattered = passLight(dustDepth, depths1, depths2, x, d, nearStar ? len : 0.0, sigma, R, kOverA,
                                   frontDepth, tableCoordinate(sigma * u_voxelLength));
        radiance += scattered * (len / u_voxelLength);  // S per voxel length (DESIGN.md "Table normalization")
#else
        // J = σ Ĵ' · litSaturation(τ_c) (bake.comp): Ĵ' from its interpolated logarithm, the
        // table's saturation at this sample's own τ; the front transmittance in the same exp:
        // three per sample, whatever the number of stars. Where every voxel around holds the
        // floor there is no source (starlight lost to opaque dust).
        vec3 source = exp(lit.rgb + u_logScale - kOverA * frontDepth) / (1.0 + u_saturation * sigma);
        radiance += sigma * len * mix(source, vec3(0.0), lessThanEqual(lit.rgb, vec3(k_litLogFloor)));
#endif
    }
#endif
    depth += sigma * len;
}

// The ray's samples [i, end), with empty-space skipping by chunks of samples: one occupancy fetch
// per chunk, at its first sample. A chunk spans less than a block edge, so it stays inside the 3³
// blocks around that sample, and u_occupancy holds the densest voxel of those (gpu_renderer.cpp).
// The inner loop then has no per-sample test (a per-sample block test cost 25% on llvmpipe).
// nearStar as marchSample's (a constant at every call). A ray already ended (its
// depth beyond the termination) marches nothing.
void marchRange(int i, int end, bool nearStar, float t0, float ds, vec3 d, float R,
                vec3 invBox, vec3 kOverA, inout vec3 radiance, inout float depth) {
    if (depth > u_terminationDepth) return;
    ivec3 lastOccupancy = textureSize(u_occupancy, 0) - 1;
    int chunk = clamp(int(u_minBlockEdge / ds), 1, 8);
    while (i < end) {
        int chunkEnd = min(i + chunk, end);
#if HAS_EMISSION == 0
        vec3 first = d * (t0 + (float(i) + 0.5) * ds);
        ivec3 block = clamp(ivec3(floor((first - u_boxOrigin) / u_blockSize)), ivec3(0), lastOccupancy);
        if (texelFetch(u_occupancy, block, 0).r <= 0.0) {
            i = chunkEnd;
            continue;
        }
#endif
        for (; i < chunkEnd; ++i) {
            marchSample(i, t0, ds, d, R, invBox, kOverA, nearStar, radiance, depth);
            // Every channel's transmittance is below the threshold (u_terminationDepth).
            if (depth > u_terminationDepth) i = end;  // ends both loops
        }
    }
}

// The steps [nearBegin, nearEnd) of a ray (t0 + (i + 1/2) ds, i < steps; t0 the start of its steps,
// the pixel's jitter included) that hold every step whose
// midpoint lies within starStepSubsamples' near distance, max(k_starNearSteps ds, 2R), of a star
// of the pass: the hull of each star's ball's chord, widened by a step each side against rounding
// (within it each step still takes the near path only if it is near). Empty (nearBegin =
// nearEnd) where the ray passes no star. The near distance scales with a step's length, and a
// jittered ray's first and last steps are up to |shift| longer (jitteredStepLength): each of them
// is in the range too where the star is within its own near distance (a hull of the longest
// step's for every step would take the near path 1.5 times as far along the ray; on a 1K draft
// of the default show the two cost the same within the noise, docs/performance.md).
void nearStarSteps(vec3 d, float t0, float ds, float R, int steps, out int nearBegin, out int nearEnd) {
    float lo = float(steps), hi = 0.0;
    float nearDistance = max(k_starNearSteps * ds, 2.0 * R);
    float endDistance = max(k_starNearSteps * (ds + abs(g_shift)), 2.0 * R);
    for (int s = 0; s < NUM_STARS; ++s) {
        vec3 toFirst = u_starPos[s] - d * (t0 + 0.5 * ds);
        vec3 toLast = u_starPos[s] - d * (t0 + (float(steps) - 0.5) * ds);
        if (dot(toFirst, toFirst) < endDistance * endDistance) {
            lo = 0.0;
            hi = max(hi, 1.0);
        }
        if (dot(toLast, toLast) < endDistance * endDistance) {
            lo = min(lo, float(steps - 1));
            hi = float(steps);
        }
        float tc = dot(u_starPos[s], d);
        vec3 q = u_starPos[s] - tc * d;
        float h2 = nearDistance * nearDistance - dot(q, q);
        if (h2 <= 0.0) continue;
        float h = sqrt(h2);
        // Midpoints in [tc − h, tc + h]: i from (tc − h − t0)/ds − 1/2 to (tc + h − t0)/ds − 1/2.
        lo = min(lo, floor((tc - h - t0) / ds - 0.5) - 1.0);
        hi = max(hi, ceil((tc + h - t0) / ds - 0.5) + 2.0);
    }
    // Clamped as floats first: a star far along the ray would overflow int.
    nearBegin = int(clamp(lo, 0.0, float(steps)));
    nearEnd = max(nearBegin, int(clamp(hi, 0.0, float(steps))));
}

// The samples [i, end) as marchRange, those in [nearBegin, nearEnd) with the near path, the others
// without: the near path's code, which on llvmpipe costs every sample of a loop that contains it
// whether taken or not (docs/performance.md "The star's own voxel"), is only in the loop of the
// steps that can be near a star.
void marchSegments(int i, int end, int nearBegin, int nearEnd, float t0, float ds, vec3 d, float R,
                   vec3 invBox, vec3 kOverA, inout vec3 radiance, inout float depth) {
    marchRange(i, min(end, nearBegin), false, t0, ds, d, R, invBox, kOverA, radiance, depth);
    marchRange(max(i, nearBegin), min(end, nearEnd), true, t0, ds, d, R, invBox, kOverA, radiance, depth);
    marchRange(max(i, nearEnd), end, false, t0, ds, d, R, invBox, kOverA, radiance, depth);
}

void main() {
    // The output images cover the region only: texel (0, 0) is the region's corner.
    ivec2 texel = ivec2(gl_GlobalInvocationID.xy);
    ivec2 pixel = texel + u_region.xy;
    if (pixel.x >= u_region.z || pixel.y >= u_region.w) return;
    vec2 uv = 2.0 * (vec2(pixel) + 0.5) / vec2(u_size) - 1.0;
    vec3 local;
    if (!generateRay(uv, u_rayParameters, local)) {
        // No ray here (outside a fisheye's circle): black, and nothing seen through.
        imageStore(u_out, texel, vec4(0.0));
        imageStore(u_transmittanceOut, texel, vec4(0.0));
        return;
    }
    vec3 d = normalize(u_rayBasis * local);

    vec3 radiance = vec3(0.0);
    vec3 kOverA = u_k * u_invAlbedo;
    // The camera ray's V-band scattering depth through the nebula so far, D = Σ σ ds. Every
    // channel's extinction is proportional to it (τ_opt,c = k_c D / a, paper 000 section 5), so
    // one scalar carries all three transmittances, T_c = exp(−k_c D / a − τ_interstellar,c),
    // and no exp is needed to advance it.
    float depth = 0.0;
    float t0, t1;
    bool inBox = clipBox(d, t0, t1);
    if (inBox) {
        // Steps of at most u_step, evenly dividing [t0, t1], a sample at each midpoint; with
        // u_jitter the steps shifted by the pixel's fraction j − 1/2 of a step, the samples at
        // t0 + (i + j) ds (march_shared.glsl rayJitter; as the CPU reference), the first and last
        // steps lengthened or shortened to end at the box (jitteredStepLength). The camera zone's
        // and the stars' steps and the chunks' occupancy take the shifted start tStart; every
        // other sample keeps the midpoint's weights, ds and its front depth ds/2 before it, so
        // that the lit program's multiply scattered source (litMultipleFactor, baked for steps
        // of ds) and the exact program's still agree. The box's entry and exit bound the zones.
        int steps = max(1, int(ceil((t1 - t0) / u_step)));
        float ds = (t1 - t0) / float(steps);
        g_steps = steps;
        g_shift = (u_jitter != 0 ? rayJitter(uint(pixel.x), uint(pixel.y)) - 0.5 : 0.0) * ds;
        float tStart = t0 + g_shift;
        // The samples this program marches, [begin, end).
        int begin = 0, end = steps;
        bool handOff = false;  // the exact program's part of a ray the lit program continues
        if (u_zoneSplit != 0) {
            // The lit volume's exact zones: a ray near a star is the exact program's, whole; the
            // others' samples closer to the camera than the camera zone (t < u_cameraZone, the
            // first `nearEnd`) too, the rest the lit program's.
            bool meets = false;
            for (int s = 0; s < u_zoneStars; ++s)
                meets = meets || rayMeetsBall(d, t0, t1, u_starPos[s], u_starZone);
            int nearEnd = clamp(int(ceil((u_cameraZone - tStart) / ds - 0.5)), 0, steps);
            if (u_zoneSplit == 1) {
                if (meets) return;
                begin = nearEnd;
                radiance = imageLoad(u_out, texel).rgb;  // the exact program's near part
                depth = imageLoad(u_transmittanceOut, texel).a;
                if (depth > u_terminationDepth) begin = steps;
            } else if (!meets) {
                end = nearEnd;
                handOff = true;
            }
        }
        float R = k_voxelSphereRadius * u_voxelLength;  // voxel sphere of equal volume (DESIGN.md)
        vec3 invBox = 1.0 / u_boxSize;
#if EXACT_SOURCE && NUM_STARS > 0
        int starBegin, starEnd;  // the steps that may be near a star
        nearStarSteps(d, tStart, ds, R, steps, starBegin, starEnd);
        marchSegments(begin, end, starBegin, starEnd, tStart, ds, d, R, invBox, kOverA, radiance, depth);
#else
        marchRange(begin, end, false, tStart, ds, d, R, invBox, kOverA, radiance, depth);
#endif
        if (handOff) {
            // A ray the lit program continues: its radiance and depth so far (a depth beyond the
            // termination ends it there).
            imageStore(u_out, texel, vec4(radiance, 1.0));
            imageStore(u_transmittanceOut, texel, vec4(0.0, 0.0, 0.0, depth));
            return;
        }
    } else if (u_zoneSplit == 1) {
        return;  // no ray through the box: the exact program wrote it
    }
    vec3 transmittance = exp(-(kOverA * depth + u_interstellar));
    imageStore(u_out, texel, vec4(radiance, 1.0));
    imageStore(u_transmittanceOut, texel, vec4(transmittance, 1.0));
}
