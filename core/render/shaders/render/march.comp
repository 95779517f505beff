#version 450
// The GPU ray-caster (paper 000 section 5; DESIGN.md "Physics notes"). One invocation per pixel:
// front-to-back through the dust box, per sample the dust depth, each star's depth-to-voxel,
// emission and the scattering table at the scattering angle; per channel depths from the
// extinction ratios; τ_opt = τ_sct / a. Mirrors src/cpu_renderer.cpp (the reference).
// World positions are relative to the camera (the CPU subtracts in double precision), so
// coordinates far from the origin keep float precision near the camera.
#include "common/constants.glsl"

// Stars per pass; the host binds one depth texture per star (units 4 to 11).
#define MAX_STARS 8

layout(local_size_x = 8, local_size_y = 8) in;
layout(rgba32f, binding = 0) uniform writeonly image2D u_out;
// The transmittance along each ray, for compositing the background after multires.
layout(rgba32f, binding = 1) uniform writeonly image2D u_transmittanceOut;

layout(binding = 0) uniform sampler3D u_dust;       // V-band τ_sct per pc
layout(binding = 1) uniform sampler3D u_emission;   // RGB radiance per pc
layout(binding = 2) uniform sampler2D u_table;      // S(τ, μ): x = μ bins, y = τ rows
layout(binding = 3) uniform sampler3D u_occupancy;  // max dust per block (nearest)
// V-band depth star → voxel, one texture per star of the pass. Separate samplers, not an array:
// llvmpipe (Mesa 22.3) returns wrong fetches from an indexed sampler array inside divergent
// control flow (found by the GPU-vs-CPU tests), so starDepth() selects with constant indices.
layout(binding = 4) uniform sampler3D u_depth0;
layout(binding = 5) uniform sampler3D u_depth1;
layout(binding = 6) uniform sampler3D u_depth2;
layout(binding = 7) uniform sampler3D u_depth3;
layout(binding = 8) uniform sampler3D u_depth4;
layout(binding = 9) uniform sampler3D u_depth5;
layout(binding = 10) uniform sampler3D u_depth6;
layout(binding = 11) uniform sampler3D u_depth7;

uniform mat3 u_rayBasis;        // direction = u_rayBasis * (u, v, 1)
uniform ivec2 u_size;           // image size at this level
uniform ivec4 u_region;         // x0, y0, x1, y1
uniform vec3 u_boxOrigin;       // camera-relative
uniform vec3 u_boxSize;
uniform vec3 u_voxelSize;
uniform float u_voxelLength;    // geometric-mean edge (pc)
uniform vec3 u_blockSize;       // occupancy block edge (pc), per axis
uniform float u_step;           // march step (pc)
uniform float u_minTransmittance;
uniform float u_densityScale;
uniform float u_invAlbedo;      // 1 / max(a, 1e-6)
uniform vec3 u_k;               // extinction ratios R, G, B
uniform vec3 u_interstellar;    // per-channel optical depth before the nebula
uniform bool u_hasEmission;
uniform vec3 u_emissionScale;   // strength times tint
uniform vec2 u_tableTau;        // τ_min, τ_max of the table rows
uniform ivec2 u_tableSize;      // μ bins, τ rows
uniform int u_starCount;
uniform vec3 u_starPos[MAX_STARS];  // camera-relative
uniform vec3 u_starLum[MAX_STARS];  // Φ_c

float starDepth(int s, vec3 uvw) {
    if (s == 0) return textureLod(u_depth0, uvw, 0.0).r;
    if (s == 1) return textureLod(u_depth1, uvw, 0.0).r;
    if (s == 2) return textureLod(u_depth2, uvw, 0.0).r;
    if (s == 3) return textureLod(u_depth3, uvw, 0.0).r;
    if (s == 4) return textureLod(u_depth4, uvw, 0.0).r;
    if (s == 5) return textureLod(u_depth5, uvw, 0.0).r;
    if (s == 6) return textureLod(u_depth6, uvw, 0.0).r;
    return textureLod(u_depth7, uvw, 0.0).r;
}

// The box's entry and exit along the ray (slab method); t0 >= 0 (the camera may be inside).
bool clipBox(vec3 d, out float t0, out float t1) {
    vec3 inv = 1.0 / d;
    vec3 ta = (u_boxOrigin - vec3(0.0)) * inv;
    vec3 tb = (u_boxOrigin + u_boxSize) * inv;
    vec3 lo = min(ta, tb), hi = max(ta, tb);
    t0 = max(max(lo.x, lo.y), max(lo.z, 0.0));
    t1 = min(min(hi.x, hi.y), hi.z);
    return t0 < t1;
}

// Texture coordinates of a camera-relative point (voxel centres at texel centres).
vec3 volumeCoord(vec3 p) { return (p - u_boxOrigin) / u_boxSize; }

// S(τ, μ) bilinear at texel centres; beyond τ_max the last row, below τ_min linear in τ
// (core/optics ScatteringTable::lookup, docs/optics.md).
float tableLookup(float tau, float mu) {
    if (!(tau > 0.0)) return 0.0;
    float rows = float(u_tableSize.y);
    float x = (clamp(mu, -1.0, 1.0) + 1.0) * 0.5;
    float scale = 1.0;
    float t = tau;
    if (t < u_tableTau.x) { scale = t / u_tableTau.x; t = u_tableTau.x; }
    float f = rows > 1.0 ? (t - u_tableTau.x) / (u_tableTau.y - u_tableTau.x) : 0.0;
    float y = (clamp(f, 0.0, 1.0) * (rows - 1.0) + 0.5) / rows;
    return scale * textureLod(u_table, vec2(x, y), 0.0).r;
}

void main() {
    ivec2 pixel = ivec2(gl_GlobalInvocationID.xy) + u_region.xy;
    if (pixel.x >= u_region.z || pixel.y >= u_region.w) return;
    vec2 uv = 2.0 * (vec2(pixel) + 0.5) / vec2(u_size) - 1.0;
    vec3 d = normalize(u_rayBasis * vec3(uv, 1.0));

    vec3 radiance = vec3(0.0);
    vec3 transmittance = exp(-u_interstellar);
    vec3 entry = transmittance;
    float t0, t1;
    if (clipBox(d, t0, t1)) {
        // Midpoint steps of at most u_step, evenly dividing [t0, t1] (as the CPU reference).
        int steps = max(1, int(ceil((t1 - t0) / u_step)));
        float ds = (t1 - t0) / float(steps);
        float R = 0.62035049 * u_voxelLength;  // voxel sphere of equal volume (DESIGN.md)
        float innerInvR2 = 3.0 / (R * R);       // mean of 1/r² over it
        int i = 0;
        ivec3 lastBlock = ivec3(-1);
        bool blockEmpty = false;
        while (i < steps) {
            float t = t0 + (float(i) + 0.5) * ds;
            vec3 x = d * t;
            vec3 uvw = volumeCoord(x);
            // Empty-space skipping: a block whose densest voxel (dilated by one voxel) is zero
            // holds no dust; jump to its far side along the ray, keeping the step grid.
            int advance = 1;
            // One occupancy fetch per block entered, not per sample.
            ivec3 block = ivec3(floor((x - u_boxOrigin) / u_blockSize));
            if (block != lastBlock) {
                lastBlock = block;
                blockEmpty = !u_hasEmission && texelFetch(u_occupancy, clamp(block, ivec3(0), textureSize(u_occupancy, 0) - 1), 0).r <= 0.0;
            }
            if (blockEmpty) {
                vec3 cell = floor((x - u_boxOrigin) / u_blockSize);
                vec3 exitPlane = (cell + step(vec3(0.0), d)) * u_blockSize + u_boxOrigin;
                vec3 texit = mix((exitPlane - x) / d, vec3(1e30), equal(d, vec3(0.0)));
                advance = max(1, int(floor(min(min(texit.x, texit.y), texit.z) / ds)));
            } else {
                float sigma = u_densityScale * textureLod(u_dust, uvw, 0.0).r;
                vec3 emitted = u_hasEmission ? u_emissionScale * textureLod(u_emission, uvw, 0.0).rgb : vec3(0.0);
                vec3 scattered = vec3(0.0);
                if (sigma > 0.0) {
                    for (int s = 0; s < MAX_STARS; ++s) {
                        if (s >= u_starCount) break;
                        vec3 toSample = x - u_starPos[s];
                        float r2 = dot(toSample, toSample);
                        float invR2 = r2 < R * R ? innerInvR2 : 1.0 / r2;
                        float mu = r2 > 0.0 ? dot(toSample, -d) * inversesqrt(r2) : 0.0;
                        // The table's voxel is lit on its surface: the depth stops at the voxel
                        // sphere's surface (the sample's own dust over R removed).
                        float tauPath = max(0.0, u_densityScale * starDepth(s, uvw) - sigma * R);
                        // Paper 000 eq. 2: F_c = Φ_c / (4π r²) exp(-k_c τ_path / a).
                        vec3 flux = u_starLum[s] * invR2 * (0.25 / PI) * exp(-u_k * tauPath * u_invAlbedo);
                        vec3 tau = u_k * sigma * u_voxelLength;
                        vec3 S = vec3(tableLookup(tau.r, mu), tableLookup(tau.g, mu), tableLookup(tau.b, mu));
                        scattered += S / u_voxelLength * flux;
                    }
                }
                vec3 kappa = u_k * sigma * u_invAlbedo;
                vec3 attenuation = exp(-kappa * ds);
                // Scattered light is dimmed by the dust in front of the voxel sphere only (the
                // table includes its self-shielding): the transmittance at t - R, never above
                // the entry's.
                float inside = min(R, (float(i) + 0.5) * ds);
                vec3 front = min(transmittance * exp(kappa * (inside - 0.5 * ds)), entry);
                // Emission constant over the step, integrated exactly; ds where κ ds is tiny.
                vec3 weight = mix((1.0 - attenuation) / max(kappa, vec3(1e-30)), vec3(ds),
                                  lessThan(kappa * ds, vec3(1e-6)));
                radiance += front * scattered * ds + transmittance * emitted * weight;
                transmittance *= attenuation;
                if (max(max(transmittance.r, transmittance.g), transmittance.b) < u_minTransmittance) advance = steps;
            }
            i += advance;
        }
    }
    imageStore(u_out, pixel, vec4(radiance, 1.0));
    imageStore(u_transmittanceOut, pixel, vec4(transmittance, 1.0));
}
