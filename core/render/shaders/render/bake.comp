#version 450
// The lit volume (issue 19; DESIGN.md "Where the model is evaluated"): the single-scattered
// source J_c = Σ_stars Φ_c/(4π r²) · exp(−k_c τ_path/a) · T_c(τ_V, μ) / l at every voxel centre of
// one pyramid level, for one pass's stars and the current camera position (μ depends on the
// camera through its position only), and the voxel's V-band τ_sct per pc. The march then reads
// both with one fetch per sample (march.comp, EXACT_SOURCE 0). The same starLight as the march's
// exact term (star_light.glsl), at the voxel's centre with no dust in front.
//
// What is stored is not J but the source per unit of dust, Ĵ_c = J_c / σ = Σ F_c T_c(τ_V, μ)/τ_V,
// with the table's saturation taken out, Ĵ'_c = Ĵ_c / litSaturation(β k_c τ_V), as its logarithm:
// the march interpolates log Ĵ' and σ trilinearly and takes J = σ Ĵ' litSaturation(β k_c σ l)
// at the sample's own σ (march_shared.glsl).
// Interpolated linearly, J itself was up to 50% too bright in dense dust (the bench nebula):
// the starlight's extinction exp(−k τ_path/a) falls by a large factor between neighbouring
// voxel centres, and a straight line between two points of an exponential lies above it. Its
// logarithm is linear in τ_path, which the exact term interpolates linearly too, and 1/r² and
// T/τ are smooth in it. Ĵ is finite where there is no dust (T/τ → its thin limit), so voxels at
// the edge of the dust interpolate as well as those inside.
//
// With HAS_MULTIPLE (the first pass of a scene with object-space multiple scattering, issue 21)
// the multiply-scattered source toward the camera is added to Ĵ here too, per unit of dust and
// converted from an emissivity to the lit volume's weighting (march_shared.glsl's
// litMultipleFactor), so that the lit march reads every order of scattering with its one fetch
// per sample. The exact program computes the zones' samples' multiply scattered light from the
// moments itself (march.comp, HAS_MULTIPLE 1): a copy of this term alone on the lit volume's grid
// for them was another 16 bytes per voxel, 256 MiB at 256³ (issue 19's memory bar;
// docs/rendering.md "The lit volume").
#include "common/constants.glsl"
#include "render/march_shared.glsl"
#include "render/star_light.glsl"

#ifndef NUM_STARS
#error "NUM_STARS must be defined (1 to 8)"
#endif

#ifndef HAS_MULTIPLE
#error "HAS_MULTIPLE must be defined (0 or 1)"
#endif
#if HAS_MULTIPLE
#include "render/multiple_source.glsl"
uniform float u_step;           // the march's step h (pc), litMultipleFactor's
uniform vec3 u_interstellarTransmittance;  // exp(−k_c τ_interstellar), as in u_starFlux
#endif

#ifndef BLOCK_EDGE
#error "BLOCK_EDGE must be defined (the occupancy block's edge in voxels)"
#endif
// One work group per occupied block (u_blocks), each invocation a run of the block's voxels
// along z: on llvmpipe both sides of a branch run for every lane, so a voxel skipped by a test in
// the shader cost what a baked one did; and one invocation per voxel spent more in the dispatch
// than in the bake (docs/performance.md "The lit volume").
layout(local_size_x = BLOCK_EDGE, local_size_y = BLOCK_EDGE, local_size_z = 1) in;
// The occupancy blocks (march.comp's u_occupancy) that hold dust in their 3³ block neighbourhood,
// x | y << 10 | z << 20 in blocks. The voxels of the other blocks hold the floor and σ 0, cleared
// when the dust changes (gpu_renderer.cpp), and the march skips them.
layout(std430, binding = 0) readonly buffer OccupiedBlocks { uint u_blocks[]; };
uniform int u_blockCount;
// rgb: log(Ĵ) − u_logScale (at least k_litLogFloor), a: σ. Float32: on llvmpipe a trilinear
// RGBA32F fetch costs less than an RGBA16F one (its half-to-float conversion; docs/performance.md
// "The lit volume"), and the float texel is what the CPU twin computes.
layout(rgba32f, binding = 0) uniform writeonly image3D u_litOut;

layout(binding = 0) uniform sampler3D u_dustDepth;  // r: dust, g, b, a: stars 0-2's depths
layout(binding = 4) uniform sampler3D u_depths1;    // stars 3-6
layout(binding = 5) uniform sampler3D u_depths2;    // star 7
uniform ivec3 u_dims;
uniform vec3 u_boxOrigin;   // camera-relative
uniform vec3 u_voxelSize;   // per axis (pc)
uniform float u_voxelLength;
uniform vec3 u_k;
uniform float u_invAlbedo;
uniform float u_logScale;
uniform vec3 u_saturation;  // β k_c l: the saturation per unit σ (litSaturation)

void bakeVoxel(ivec3 v) {
    vec4 depths0 = texelFetch(u_dustDepth, v, 0);
    float sigma = u_densityScale * depths0.r;
    vec3 x = u_boxOrigin + (vec3(v) + 0.5) * u_voxelSize;
    float len = length(x);
    vec3 d = len > 0.0 ? x / len : vec3(0.0, 0.0, -1.0);  // at the camera any direction will do
    float R = k_voxelSphereRadius * u_voxelLength;
    vec4 depths1 = vec4(0.0);
    float depths2 = 0.0;
#if NUM_STARS > 3
    depths1 = texelFetch(u_depths1, v, 0);
#endif
#if NUM_STARS > 7
    depths2 = texelFetch(u_depths2, v, 0).r;
#endif
    // T/τ at the voxel's τ_V, or its thin limit (the first table row's slope) below half a row.
    float tau = max(sigma * u_voxelLength, 0.5 / u_tableInvStep);
    vec3 kOverA = u_k * u_invAlbedo;
    vec3 perDust = passLight(depths0, depths1, depths2, x, d, sigma, R, kOverA, 0.0, tableCoordinate(tau)) / tau;
#if HAS_MULTIPLE
    vec3 kappa = kOverA * sigma;
    vec3 multiple = u_interstellarTransmittance * u_k * multipleSource(x, -d) *
                    vec3(litMultipleFactor(kappa.r, R, u_step), litMultipleFactor(kappa.g, R, u_step),
                         litMultipleFactor(kappa.b, R, u_step));
    perDust += multiple;
#endif
    perDust *= 1.0 + u_saturation * sigma;
    vec3 logged = max(log(max(perDust, vec3(1e-38))) - u_logScale, vec3(k_litLogFloor));
    imageStore(u_litOut, v, vec4(logged, sigma));
}

void main() {
    uint b = gl_WorkGroupID.x + gl_WorkGroupID.y * gl_NumWorkGroups.x;
    if (b >= uint(u_blockCount)) return;
    uint code = u_blocks[b];
    ivec3 block = ivec3(code & 1023u, (code >> 10) & 1023u, code >> 20);
    ivec3 first = block * BLOCK_EDGE + ivec3(gl_LocalInvocationID.xy, 0);
    if (any(greaterThanEqual(first, u_dims))) return;
    for (int z = first.z; z < min(first.z + BLOCK_EDGE, u_dims.z); ++z) bakeVoxel(ivec3(first.xy, z));
}
