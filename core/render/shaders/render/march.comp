#version 450
// The GPU ray-caster (paper 000 section 5; DESIGN.md "Physics notes"). One invocation per pixel:
// front-to-back through the dust box, per sample the dust depth, each star's depth-to-voxel,
// emission and the scattering table at the scattering angle; per channel depths from the
// extinction ratios; τ_opt = τ_sct / a. Mirrors src/cpu_renderer.cpp (the reference).
// World positions are relative to the camera (the CPU subtracts in double precision), so
// coordinates far from the origin keep float precision near the camera.
//
// Program variants (gpu_renderer.cpp compiles one per combination): NUM_STARS, 0 to 8, the stars
// of this pass, and HAS_EMISSION, 0 or 1. With both constant, every star's code and texture are
// fixed at compile time: on llvmpipe a runtime star loop and a sampler chosen by a runtime index
// (an if-chain over eight samplers) ran 5-10 times slower (docs/performance.md "Render").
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
#define MAX_STARS 8

layout(local_size_x = 8, local_size_y = 8) in;
layout(rgba32f, binding = 0) uniform writeonly image2D u_out;  // the region's pixels
// The transmittance along each ray, for compositing the background after multires.
layout(rgba32f, binding = 1) uniform writeonly image2D u_transmittanceOut;

// r: V-band τ_sct per pc of the dust; g, b, a: the V-band depth star → voxel of stars 0, 1, 2 of
// the pass. One trilinear fetch gives a sample's dust and its first three stars' depths.
layout(binding = 0) uniform sampler3D u_dustDepth;
layout(binding = 1) uniform sampler3D u_emission;   // RGB radiance per pc
// rgb: T_c(τ_V, μ) = S(k_c τ_V, μ): x = μ bins, y = rows on a uniform grid in τ_V
// (channel_table.h), the last row every channel's saturation.
layout(binding = 2) uniform sampler2D u_table;
// The densest voxel of each block's 3³ block neighbourhood (nearest).
layout(binding = 3) uniform sampler3D u_occupancy;
layout(binding = 4) uniform sampler3D u_depths1;    // r, g, b, a: stars 3, 4, 5, 6
layout(binding = 5) uniform sampler3D u_depths2;    // r: star 7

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
uniform float u_densityScale;
uniform float u_invAlbedo;      // 1 / max(a, 1e-6)
uniform vec3 u_k;               // extinction ratios R, G, B
uniform vec3 u_interstellar;    // per-channel optical depth before the nebula
uniform vec3 u_emissionScale;   // strength times tint
uniform float u_tableInvStep;   // table rows per unit τ_V
uniform float u_tableLastRow;   // rows − 1
uniform float u_tableInvRows;   // 1 / rows
uniform vec3 u_starPos[MAX_STARS];  // camera-relative
// Φ_c / (4π) exp(−τ_interstellar,c): the interstellar extinction before the nebula included.
uniform vec3 u_starFlux[MAX_STARS];
// The depth D beyond which every channel's transmittance exp(−k_c D / a − τ_interstellar,c) is
// below u_minTransmittance.
uniform float u_terminationDepth;

// The texture coordinate y of τ_V in u_table: row τ_V / step at texel centres, the last row beyond.
float tableCoordinate(float tauV) {
    return (min(tauV * u_tableInvStep, u_tableLastRow) + 0.5) * u_tableInvRows;
}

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

// One star's scattered light at the sample, per unit length times l (the caller divides by l),
// dimmed by the dust in front of the sample: paper 000 eq. 2, F_c = Φ_c / (4π r²)
// exp(−k_c τ_path / a), times the table T_c(τ_V, μ), times the camera ray's transmittance
// exp(−k_c D_front / a) in front of the voxel sphere. The two extinctions share one exp per
// channel (and the interstellar extinction is in u_starFlux). μ is the cosine between the
// starlight's direction of travel and the direction to the camera. s is a compile-time constant.
vec3 starLight(int s, float depthV, vec3 x, vec3 d, float sigma, float R,
               vec3 kOverA, float frontDepth, float tableY) {
    vec3 toSample = x - u_starPos[s];
    float r2 = dot(toSample, toSample);
    float invR2 = starInverseSquare(r2, R);
    float mu = r2 > 0.0 ? dot(toSample, -d) * inversesqrt(r2) : 0.0;
    // The table's voxel is lit on its surface: the depth stops at the voxel sphere's surface
    // (the sample's own dust over R removed).
    float tauPath = max(0.0, u_densityScale * depthV - sigma * R);
    vec3 flux = u_starFlux[s] * (invR2 * exp(-kOverA * (tauPath + frontDepth)));
    vec2 tc = vec2(clamp(mu, -1.0, 1.0) * 0.5 + 0.5, tableY);
    return textureLod(u_table, tc, 0.0).rgb * flux;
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
    if (clipBox(d, t0, t1)) {
        // Midpoint steps of at most u_step, evenly dividing [t0, t1] (as the CPU reference).
        int steps = max(1, int(ceil((t1 - t0) / u_step)));
        float ds = (t1 - t0) / float(steps);
        float R = k_voxelSphereRadius * u_voxelLength;  // voxel sphere of equal volume (DESIGN.md)
        ivec3 lastOccupancy = textureSize(u_occupancy, 0) - 1;
        vec3 invBox = 1.0 / u_boxSize;
        // Empty-space skipping by chunks of samples: one occupancy fetch per chunk, at its first
        // sample. A chunk spans less than a block edge, so it stays inside the 3³ blocks around
        // that sample, and u_occupancy holds the densest voxel of those (gpu_renderer.cpp). The
        // inner loop then has no per-sample test (a per-sample block test cost 25% on llvmpipe).
        int chunk = clamp(int(u_minBlockEdge / ds), 1, 8);
        int i = 0;
        while (i < steps) {
            int end = min(i + chunk, steps);
#if HAS_EMISSION == 0
            vec3 first = d * (t0 + (float(i) + 0.5) * ds);
            ivec3 block = clamp(ivec3(floor((first - u_boxOrigin) / u_blockSize)), ivec3(0), lastOccupancy);
            if (texelFetch(u_occupancy, block, 0).r <= 0.0) {
                i = end;
                continue;
            }
#endif
            for (; i < end; ++i) {
                float t = t0 + (float(i) + 0.5) * ds;
                vec3 x = d * t;
                vec3 uvw = (x - u_boxOrigin) * invBox;  // voxel centres at texel centres
                vec4 dustDepth = textureLod(u_dustDepth, uvw, 0.0);
                float sigma = u_densityScale * dustDepth.r;
#if HAS_EMISSION
                vec3 emitted = u_emissionScale * textureLod(u_emission, uvw, 0.0).rgb;
                vec3 kappa = kOverA * sigma;
                vec3 transmittance = exp(-(kOverA * depth + u_interstellar));
                // Emission constant over the step, integrated exactly (march_shared.glsl).
                vec3 weight = vec3(emissionStepWeight(kappa.r, ds), emissionStepWeight(kappa.g, ds),
                                   emissionStepWeight(kappa.b, ds));
                radiance += transmittance * emitted * weight;
#endif
#if NUM_STARS > 0
                if (sigma > 0.0) {
                    // Scattered light is dimmed by the dust in front of the voxel sphere only (the
                    // table includes its self-shielding): the depth at t − R, the last R taken at
                    // the sample's density, never below the entry's (as the CPU reference).
                    float inside = min(R, (float(i) + 0.5) * ds);
                    float frontDepth = max(0.0, depth - sigma * (inside - 0.5 * ds));
                    // The table row of this sample's V-band voxel depth τ_V = σ l, shared by every
                    // star and channel; beyond the last row every channel is saturated.
                    float tableY = tableCoordinate(sigma * u_voxelLength);
                    vec3 scattered = starLight(0, dustDepth.g, x, d, sigma, R, kOverA, frontDepth, tableY);
#if NUM_STARS > 1
                    scattered += starLight(1, dustDepth.b, x, d, sigma, R, kOverA, frontDepth, tableY);
#endif
#if NUM_STARS > 2
                    scattered += starLight(2, dustDepth.a, x, d, sigma, R, kOverA, frontDepth, tableY);
#endif
#if NUM_STARS > 3
                    vec4 depths1 = textureLod(u_depths1, uvw, 0.0);
                    scattered += starLight(3, depths1.r, x, d, sigma, R, kOverA, frontDepth, tableY);
#if NUM_STARS > 4
                    scattered += starLight(4, depths1.g, x, d, sigma, R, kOverA, frontDepth, tableY);
#endif
#if NUM_STARS > 5
                    scattered += starLight(5, depths1.b, x, d, sigma, R, kOverA, frontDepth, tableY);
#endif
#if NUM_STARS > 6
                    scattered += starLight(6, depths1.a, x, d, sigma, R, kOverA, frontDepth, tableY);
#endif
#endif
#if NUM_STARS > 7
                    scattered += starLight(7, textureLod(u_depths2, uvw, 0.0).r, x, d, sigma, R, kOverA, frontDepth, tableY);
#endif
                    radiance += scattered * (ds / u_voxelLength);  // S per voxel length (DESIGN.md "Table normalization")
                }
#endif
                depth += sigma * ds;
                // Every channel's transmittance is below the threshold (u_terminationDepth).
                if (depth > u_terminationDepth) i = steps;  // ends both loops
            }
        }
    }
    vec3 transmittance = exp(-(kOverA * depth + u_interstellar));
    imageStore(u_out, texel, vec4(radiance, 1.0));
    imageStore(u_transmittanceOut, texel, vec4(transmittance, 1.0));
}
