// What the GPU march (march.comp, float) and the CPU reference (cpu_renderer.cpp, double) share,
// written once so that the two cannot drift (issue 17 item 2: the emission integral's small-κ
// switch was 1e-8 on the CPU and 1e-6 on the GPU). The reference stays an independent
// implementation of the march itself; these are its constants and closed-form pieces.
#ifndef DUSTDOME_RENDER_MARCH_SHARED
#define DUSTDOME_RENDER_MARCH_SHARED
#include "common/shared.glsl"

// The voxel sphere of equal volume, R = l (3/4π)^{1/3} (DESIGN.md "Monte-Carlo voxel table"):
// the scattering table's model (cpu_renderer.cpp checks at compile time that this is
// optics::k_voxelSphereRadius).
DD_CONST k_voxelSphereRadius = 0.62035049089940001;

// The albedo below which dust is treated as a pure absorber: τ_opt = τ_sct / a would divide by
// zero at a = 0 (the dust is then black and opaque, the finite limit).
DD_CONST k_minAlbedo = 1e-6;

// The flux factor 1/r² of a star at squared distance r2, with the mean of 1/r² over the voxel
// sphere of radius R, 3/R², inside it (DESIGN.md "Illumination").
DD_FUNC DD_REAL starInverseSquare(DD_REAL r2, DD_REAL R) {
    return r2 < R * R ? 3.0 / (R * R) : 1.0 / r2;
}

// The emission of one step of length ds through extinction κ, emission constant over the step:
// ∫_0^ds e^{−κ s} ds = (1 − e^{−x}) / κ with x = κ ds. Below x = k_thinEmissionStep its series
// ds (1 − x/2 + x²/6) (truncation below x³/24 ≈ 4e-8) replaces it: in float the subtraction
// 1 − e^{−x} keeps about 6e-8 / x of relative precision (6% at x = 1e-6).
DD_CONST k_thinEmissionStep = 1e-2;
DD_FUNC DD_REAL emissionStepWeight(DD_REAL kappa, DD_REAL ds) {
    DD_REAL x = kappa * ds;
    if (x < k_thinEmissionStep) return ds * (1.0 - x * (0.5 - x / 6.0));
    return (1.0 - exp(-x)) / kappa;
}

// The camera ray's V-band scattering depth D beyond which every channel's transmittance
// exp(−k_c D / a − k_c τ_interstellar) is below minTransmittance: the march stops there
// (MarchSettings::minTransmittance). D = max over c of (−ln T_min − k_c τ_is) a / k_c, capped at
// the largest float.
DD_FUNC DD_REAL terminationDepth(DD_REAL minTransmittance, DD_VEC3 k, DD_REAL albedo,
                                 DD_REAL interstellarV) {
    DD_REAL a = max(albedo, k_minAlbedo);
    DD_REAL d = 0.0;
    d = max(d, (-log(minTransmittance) - k.x * interstellarV) * a / k.x);
    d = max(d, (-log(minTransmittance) - k.y * interstellarV) * a / k.y);
    d = max(d, (-log(minTransmittance) - k.z * interstellarV) * a / k.z);
    return min(d, 3.0e38);
}
#endif
