#version 450
// The reference's camera paths (accuracy/src/path_tracer.cpp, tracePath) on the GL: one
// invocation per pixel and channel, SAMPLES paths each, for measuring whether a GPU reference
// pays (issue #21 item 8; docs/performance.md "The reference on the GL"). The estimator as it was
// when measured (the CPU's now gathers the stars' light along each segment's line), in
// single precision, for dust and point stars (no emission, no background): delta tracking to
// real collisions, next-event estimation at tentative collisions with ratio-tracked
// transmittance, Henyey-Greenstein scattering, Russian roulette. Its random numbers are its own
// (PCG), so it agrees with the CPU in distribution, not path by path.
#include "common/constants.glsl"

layout(local_size_x = 64) in;

#ifndef MAX_STARS
#define MAX_STARS 8
#endif

layout(binding = 0) uniform sampler3D u_dust;  // level 0, trilinear, clamped to the edge voxels
layout(std430, binding = 0) readonly buffer Directions { vec4 directions[]; };  // per pixel
// Per pixel and channel: the running sum and sum of squares of the paths' radiance.
layout(std430, binding = 1) buffer Sums { vec2 sums[]; };

uniform int u_count;            // pixels × 3
uniform uint u_seed;            // this pass's seed
uniform int u_samples;          // paths per invocation this pass
uniform vec3 u_camera;          // world position of the camera
uniform vec3 u_boxOrigin, u_boxSize;
uniform vec3 u_scale;           // s_c = densityScale k_c / a per channel (path_tracer.cpp prepare)
uniform vec3 u_majorant;        // σ̄ per channel
uniform float u_albedo;
uniform float u_extent;         // the box's longest edge
uniform float u_g;              // Henyey-Greenstein asymmetry
uniform int u_maxScatterings;
uniform int u_stars;
uniform vec3 u_starPos[MAX_STARS];
uniform vec3 u_starLum[MAX_STARS];  // Φ_c per channel

// Direct-light connections per crossing of the bounds, as path_tracer.cpp's k_directPerCrossing.
const float DIRECT_PER_CROSSING = 16.0;
const float ROULETTE_WEIGHT = 0.1;  // transport.h k_rouletteWeight

// PCG (O'Neill 2014, "PCG: a family of simple fast space-efficient statistically good
// algorithms for random number generation", the RXS-M-XS 32-bit output).
uint g_state;
float uniform01() {
    g_state = g_state * 747796405u + 2891336453u;
    uint w = ((g_state >> ((g_state >> 28u) + 4u)) ^ g_state) * 277803737u;
    w = (w >> 22u) ^ w;
    return float(w >> 8) * (1.0 / 16777216.0);  // [0, 1), 24 bits
}
// An exponential free path of unit rate: −ln(1 − ξ), finite since 1 − ξ ≥ 2^-24.
float exponential() { return -log(1.0 - uniform01()); }

int g_channel;
float sigmaExt(vec3 p) {
    const vec3 u = (p - u_boxOrigin) / u_boxSize;
    if (any(lessThan(u, vec3(0.0))) || any(greaterThan(u, vec3(1.0)))) return 0.0;
    return u_scale[g_channel] * texture(u_dust, u).r;
}

// The ray's parameter interval inside the box (the slab method); false when it misses.
bool clipRay(vec3 o, vec3 d, out float t0, out float t1) {
    const vec3 inv = 1.0 / d;
    const vec3 a = (u_boxOrigin - o) * inv, b = (u_boxOrigin + u_boxSize - o) * inv;
    const vec3 lo = min(a, b), hi = max(a, b);
    t0 = max(max(max(lo.x, lo.y), lo.z), 0.0);
    t1 = min(min(hi.x, hi.y), hi.z);
    return t0 < t1;
}

// Ratio tracking (Cramer 1978; Novák et al. 2014 eq. 6), with transport.h's roulette below 1e-3.
float ratioTrack(vec3 o, vec3 d, float t0, float t1) {
    const float invMajorant = 1.0 / u_majorant[g_channel];
    float T = 1.0, t = t0;
    for (;;) {
        t += exponential() * invMajorant;
        if (!(t < t1)) return T;
        T *= 1.0 - sigmaExt(o + t * d) * invMajorant;
        if (T < 1e-3) {
            if (uniform01() < 0.5) return 0.0;
            T *= 2.0;
        }
    }
}

// Paper 000 eq. 1, normalized over μ.
float hgPdf(float mu) {
    const float d = 1.0 + u_g * u_g - 2.0 * u_g * mu;
    return (1.0 - u_g * u_g) / (2.0 * d * sqrt(d));
}
// Paper 000 appendix: μ = (1/2g) [1 + g² − ((1 − g²)/(1 − g + 2gξ))²]; isotropic below 1e-4
// (the first-order branch of optics::HenyeyGreenstein).
float hgSample(float xi) {
    if (abs(u_g) < 1e-4) {
        const float s = 2.0 * xi - 1.0;
        return s + 1.5 * u_g * (1.0 - s * s);
    }
    const float t = (1.0 - u_g * u_g) / (1.0 - u_g + 2.0 * u_g * xi);
    return clamp((1.0 + u_g * u_g - t * t) / (2.0 * u_g), -1.0, 1.0);
}

// transport.h rotateDirection (Duff et al. 2017, listing 3).
vec3 rotateDirection(vec3 d, float mu, float xiPhi) {
    const float sgn = d.z >= 0.0 ? 1.0 : -1.0;
    const float a = -1.0 / (sgn + d.z);
    const float b = d.x * d.y * a;
    const vec3 t1 = vec3(1.0 + sgn * d.x * d.x * a, sgn * b, -sgn * d.x);
    const vec3 t2 = vec3(b, sgn + d.y * d.y * a, -d.y);
    const float sinTheta = sqrt(max(0.0, 1.0 - mu * mu));
    const float phi = 2.0 * PI * xiPhi;
    return normalize(sinTheta * cos(phi) * t1 + sinTheta * sin(phi) * t2 + mu * d);
}

// Next-event estimation to every star from x, the path arriving along d (path_tracer.cpp direct).
float direct(vec3 x0, vec3 dir) {
    float sum = 0.0;
    for (int s = 0; s < u_stars; ++s) {
        const vec3 v = u_starPos[s] - x0;
        const float r2 = dot(v, v);
        if (!(r2 > 0.0)) continue;
        const float r = sqrt(r2);
        const vec3 w = v / r;
        const float mu = dot(w, dir);
        float s0, s1, T = 1.0;
        if (clipRay(x0, w, s0, s1) && s0 < r) T = ratioTrack(x0, w, s0, min(s1, r));
        if (T > 0.0) sum += hgPdf(mu) / (2.0 * PI) * u_starLum[s][g_channel] / (4.0 * PI * r2) * T;
    }
    return sum;
}

float tracePath(vec3 x, vec3 d) {
    float L = 0.0, throughput = 1.0;
    const float majorant = u_majorant[g_channel];
    const float invMajorant = 1.0 / majorant;
    const float connectProbability = min(1.0, DIRECT_PER_CROSSING * invMajorant / u_extent);
    for (int scatterings = 0;; ++scatterings) {
        float t0, t1;
        if (!clipRay(x, d, t0, t1)) return L;
        // Delta tracking (Woodcock et al. 1965), the direct light gathered at tentative
        // collisions (Novák et al. 2018 eq. 16), as path_tracer.cpp.
        float t = t0;
        bool real = false;
        for (;;) {
            t += exponential() * invMajorant;
            if (!(t < t1)) break;
            const vec3 p = x + t * d;
            const float sigma = sigmaExt(p);
            if (u_stars > 0 && sigma > 0.0 && uniform01() < connectProbability)
                L += throughput * u_albedo * sigma * invMajorant / connectProbability * direct(p, d);
            if (uniform01() * majorant < sigma) {
                real = true;
                break;
            }
        }
        if (!real) return L;
        x += t * d;
        throughput *= u_albedo;
        if (scatterings + 1 >= u_maxScatterings) return L;
        if (throughput < ROULETTE_WEIGHT) {
            if (uniform01() * ROULETTE_WEIGHT >= throughput) return L;
            throughput = ROULETTE_WEIGHT;
        }
        const float mu = hgSample(uniform01());
        d = rotateDirection(d, mu, uniform01());
    }
}

void main() {
    const int id = int(gl_GlobalInvocationID.x);
    if (id >= u_count) return;
    g_channel = id % 3;
    // One stream per invocation and pass: the seed and the id through a hash (Jarzynski & Olano
    // 2020, "Hash functions for GPU rendering", the PCG hash).
    uint h = uint(id) * 747796405u + (u_seed * 2654435761u + 2891336453u);
    h = ((h >> ((h >> 28u) + 4u)) ^ h) * 277803737u;
    g_state = (h >> 22u) ^ h;
    const vec3 dir = directions[id / 3].xyz;
    vec2 acc = sums[id];
    for (int s = 0; s < u_samples; ++s) {
        const float L = tracePath(u_camera, dir);
        acc += vec2(L, L * L);
    }
    sums[id] = acc;
}
