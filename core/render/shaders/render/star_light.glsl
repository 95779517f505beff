// A star's single-scattered light at a point (paper 000 eq. 2 with the voxel table; DESIGN.md
// "Illumination"), shared by the march's exact per-sample term (march.comp) and the lit volume's
// bake (bake.comp), so that both evaluate the model with the same code. The stars are those of
// one pass (at most MAX_STARS); their positions are camera-relative.
#define MAX_STARS 8
#include "optics/table_mu.glsl"

// rgb: T_c(τ_V, μ) = S(k_c τ_V, μ): x = μ bins (uniform in tableMuCoordinate,
// optics/table_mu.glsl), y = rows on a uniform grid in τ_V (channel_table.h), the last row every
// channel's saturation.
layout(binding = 2) uniform sampler2D u_table;
uniform float u_densityScale;
uniform float u_tableInvStep;   // table rows per unit τ_V
uniform float u_tableLastRow;   // rows − 1
uniform float u_tableInvRows;   // 1 / rows
uniform float u_tableMuEdgeGap; // 1 − μ_e of the μ grid's forward clamp (TableGrid::muEdgeGap)
uniform float u_tableMuLo;      // and its stretched coordinate's terms (optics::tableMuStretchRange)
uniform float u_tableMuInvSpan;
uniform vec3 u_starPos[MAX_STARS];  // camera-relative
// Φ_c / (4π) exp(−τ_interstellar,c): the interstellar extinction before the nebula included.
uniform vec3 u_starFlux[MAX_STARS];

// The texture coordinate y of τ_V in u_table: row τ_V / step at texel centres, the last row beyond.
float tableCoordinate(float tauV) {
    return (min(tauV * u_tableInvStep, u_tableLastRow) + 0.5) * u_tableInvRows;
}

// One star's scattered light at x, per unit length times l (the caller divides by l), dimmed by
// the dust in front of x: paper 000 eq. 2, F_c = Φ_c / (4π r²) exp(−k_c τ_path / a), times the
// table T_c(τ_V, μ), times the camera ray's transmittance exp(−k_c D_front / a) in front of the
// voxel sphere (frontDepth 0: none). The two extinctions share one exp per channel (and the
// interstellar extinction is in u_starFlux). d is the unit direction from the camera to x; μ the
// cosine between the starlight's direction of travel and the direction to the camera. s is a
// compile-time constant. ds: the march's step centred on x, over which 1/r² and μ are integrated
// near the star (march_shared.glsl starStepSubsamples; the mean over the step is returned), or 0
// for the value at the point x (the bake's, with the voxel sphere's mean 3/R² inside it).
vec3 starLight(int s, float depthV, vec3 x, vec3 d, float ds, float sigma, float R,
               vec3 kOverA, float frontDepth, float tableY) {
    vec3 toStar = u_starPos[s] - x;
    // The table's voxel is lit on its surface: the depth stops at the voxel sphere's surface
    // (the sample's own dust over R removed).
    float tauPath = max(0.0, u_densityScale * depthV - sigma * R);
    vec3 flux = u_starFlux[s] * exp(-kOverA * (tauPath + frontDepth));
    float theta0, dTheta, weight;
    int n = starStepSubsamples(toStar, d, ds, R, theta0, dTheta, weight);
    if (n > 0) {
        // Near the star: the step's equiangular sub-samples, each with its own μ, the table's row
        // (the sample's τ_V), the star's depth and the front transmittance the step's.
        vec3 light = vec3(0.0);
        for (int j = 0; j < n; ++j) {
            float oneMinusMu;
            float mu = starSubsampleMu(theta0 + (float(j) + 0.5) * dTheta, oneMinusMu);
            light += textureLod(u_table, vec2(tableMuCoordinateIn(mu, oneMinusMu, u_tableMuEdgeGap, u_tableMuLo, u_tableMuInvSpan), tableY), 0.0).rgb;
        }
        return light * (weight * flux);
    }
    float r2 = dot(toStar, toStar);
    float invR2 = starInverseSquare(r2, R);
    // On the star itself (r2 = 0) the direction is undefined: μ = 0 there.
    vec3 dir = r2 > 0.0 ? -toStar * inversesqrt(r2) : vec3(0.0);
    float mu = r2 > 0.0 ? dot(dir, -d) : 0.0;
    // 1 − μ = |dir + d|²/2 (unit vectors), without the cancellation of 1 − μ near the forward
    // peak, where the table's bins are finest (optics/table_mu.glsl).
    vec3 q = dir + d;
    float oneMinusMu = r2 > 0.0 ? 0.5 * dot(q, q) : 1.0;
    vec2 tc = vec2(tableMuCoordinateIn(mu, oneMinusMu, u_tableMuEdgeGap, u_tableMuLo, u_tableMuInvSpan), tableY);
    return textureLod(u_table, tc, 0.0).rgb * (flux * invR2);
}

// The sum of starLight over the pass's NUM_STARS stars at x, whose V-band depths are
// depths0.gba (stars 0-2; r is the dust), depths1 (stars 3-6) and depths2 (star 7), over the
// march's step ds (0: at the point x).
vec3 passLight(vec4 depths0, vec4 depths1, float depths2, vec3 x, vec3 d, float ds, float sigma, float R,
               vec3 kOverA, float frontDepth, float tableY) {
    vec3 light = vec3(0.0);
#if NUM_STARS > 0
    light += starLight(0, depths0.g, x, d, ds, sigma, R, kOverA, frontDepth, tableY);
#endif
#if NUM_STARS > 1
    light += starLight(1, depths0.b, x, d, ds, sigma, R, kOverA, frontDepth, tableY);
#endif
#if NUM_STARS > 2
    light += starLight(2, depths0.a, x, d, ds, sigma, R, kOverA, frontDepth, tableY);
#endif
#if NUM_STARS > 3
    light += starLight(3, depths1.r, x, d, ds, sigma, R, kOverA, frontDepth, tableY);
#endif
#if NUM_STARS > 4
    light += starLight(4, depths1.g, x, d, ds, sigma, R, kOverA, frontDepth, tableY);
#endif
#if NUM_STARS > 5
    light += starLight(5, depths1.b, x, d, ds, sigma, R, kOverA, frontDepth, tableY);
#endif
#if NUM_STARS > 6
    light += starLight(6, depths1.a, x, d, ds, sigma, R, kOverA, frontDepth, tableY);
#endif
#if NUM_STARS > 7
    light += starLight(7, depths2, x, d, ds, sigma, R, kOverA, frontDepth, tableY);
#endif
    return light;
}

// The value at the point x (the lit volume's bake at the voxel centres, bake.comp).
vec3 passLight(vec4 depths0, vec4 depths1, float depths2, vec3 x, vec3 d, float sigma, float R,
               vec3 kOverA, float frontDepth, float tableY) {
    return passLight(depths0, depths1, depths2, x, d, 0.0, sigma, R, kOverA, frontDepth, tableY);
}
