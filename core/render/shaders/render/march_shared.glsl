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

// Where in its step each sample of a ray lies, per pixel (issue 19 item 6; docs/rendering.md
// "Banding"): with the fixed step every ray of a view puts its samples at the same depths from its
// entry, so the step's quadrature error, alike in neighbouring pixels, draws concentric arcs and
// diagonal streaks (wood grain) at the draft and preview steps. Shifting the steps of pixel (x, y)
// by a fraction of a step, its samples at t0 + (i + j) ds instead of the midpoints (j = 1/2),
// turns the arcs into fine noise. j is the R2 sequence's dither (Roberts 2018, "The unreasonable
// effectiveness of quasirandom sequences", section "Dithering": j = frac(x/φ₂ + y/φ₂²), φ₂ =
// 1.32471795... the plastic number), a low-discrepancy pattern over neighbouring pixels; fixed per
// pixel, so a still camera's frames do not shimmer. In 16-bit fixed point (65536/φ₂ = 49471.4,
// 65536/φ₂² = 37345.0; the products wrap in 32 bits alike), so that float and double compute the
// same offset exactly, half a unit of the last place keeping it inside (0, 1).
DD_FUNC DD_REAL rayJitter(DD_UINT x, DD_UINT y) {
    DD_UINT h = (x * 49471u + y * 37345u) & 65535u;
    return (DD_REAL(h) + 0.5) / 65536.0;
}
// The steps of a ray of n steps of ds from its entry, shifted by shift = (j − 1/2) ds (the samples
// at entry + (i + j) ds), still cover exactly the ray's [entry, exit]: the first begins at the entry
// and the last ends at the exit, the others are ds long. This is step i's length. Shifting the
// whole tiling instead counted (j − 1/2) ds beyond each end (behind the camera, when it is inside
// the dust): a per-pixel error of about (j − 1/2) κ ds at a camera in dense dust, which the accuracy
// gate saw (tau 10 smooth inside, draft, display 4.94% -> 5.62%; docs/rendering.md "Banding").
DD_FUNC DD_REAL jitteredStepLength(int i, int n, DD_REAL ds, DD_REAL shift) {
    DD_REAL length = ds;
    if (i == 0) length += shift;
    if (i == n - 1) length -= shift;
    return length;
}
// The scattered light of a sample is dimmed by the dust in front of its voxel sphere only (the
// table includes its self-shielding): the camera ray's depth at t − R, never before the entry, the
// last part taken at the sample's density σ. This is that part's length, which the march takes
// off its running depth (at the sample's step's start) as σ times it: min(R, the sample's distance
// from the entry) less the part of its step before it. Step i's sample lies (i + 1/2) ds + shift
// from the entry and ds/2 into its step, the first step's shift more (jitteredStepLength).
DD_FUNC DD_REAL sampleFrontSpan(int i, DD_REAL ds, DD_REAL shift, DD_REAL R) {
    DD_REAL inside = min(R, (DD_REAL(i) + 0.5) * ds + shift);
    DD_REAL intoStep = 0.5 * ds + (i == 0 ? shift : 0.0);
    return inside - intoStep;
}

// The flux factor 1/r² of a star at squared distance r2, with the mean of 1/r² over the voxel
// sphere of radius R, 3/R², inside it (DESIGN.md "Illumination"): the value at a point, which the
// lit volume's bake takes at the voxel centres. The march integrates 1/r² over its steps instead
// (starStepSubsamples below).
DD_FUNC DD_REAL starInverseSquare(DD_REAL r2, DD_REAL R) {
    return r2 < R * R ? 3.0 / (R * R) : 1.0 / r2;
}

// The star's light along one march step near the star (issue 21; docs/rendering.md "The star's
// own voxel"). A step of length ds is a straight segment; with t measured along it from the point
// of closest approach to the star, at impact parameter b, the line integral of 1/r² is
//     ∫ dt / (b² + t²) = (atan(t1/b) − atan(t0/b)) / b
// (the Lorentzian's antiderivative; the same line integral gives the reference's equiangular
// sampling, Kulla & Fajardo 2012 eq. 4-6), whose peak π/b a ray passing the star needs: the point
// sample of 1/r² misses it, and the voxel sphere's mean 3/R² made a plateau 6√(R² − b²)/R²
// (0.52-0.74 of the peak pixel, docs/accuracy.md "The camera inside"). The other factors of the
// source vary along the step too, the scattering angle fastest: with t = b tan θ the star's light
// is uniform in θ (dt/r² = dθ/b) and μ = −sin θ exactly (the starlight's direction of travel
// against the direction to the camera, for a ray running along +t away from the camera). So the
// step is cut into n equal parts of θ (equiangular sub-samples, Kulla & Fajardo 2012), each with
// its own μ and the weight dθ/(b ds), and the weights add up to the exact mean of 1/r² over the step.
// Steps whose midpoint is farther than k_starNearSteps steps (and two voxel spheres) from the
// star keep the point sample: there a step subtends less than 1/k_starNearSteps rad at the star
// and the midpoint rule on 1/r² errs by at most (ds²/24)·max|f''/f| = (ds/r)²/4 ≈ 0.4% of that
// step's light (f = 1/(b² + t²), f''/f = (6t² − 2b²)/r⁴), so the switch shows no edge. Sub-samples are at most k_starSubsampleAngle = π/32 apart in θ (the midpoint
// rule on the HG phase function across one of them errs by (Δθ²/24) |p''/p| ≈ 0.5% at g = 0.6),
// at most 32 per step (Δθ ≤ π).
DD_CONST k_starNearSteps = 8.0;
DD_CONST k_starSubsampleAngle = 0.098174770424681038;  // π/32
// A ray through the star itself (b = 0) has an infinite line integral: b is floored at this
// fraction of R. A ray that close lies in the pixel of the star's own point image, which outshines
// the light scattered there by far (the ratio is about σ p(1) w²/(2b) for a pixel of footprint w);
// the floor keeps every value finite in float (at most π/(1e-3 R) per unit length times the
// step's mean).
DD_CONST k_starMinImpact = 1e-3;

// For one step of length ds centred on the sample (toStar: the star's position less the sample's,
// d the ray's unit direction), the number n of equiangular sub-samples (0: the step is far from
// the star, or a point, ds = 0: take the point sample), the angle theta0 of the step's start, the
// sub-samples' spacing dTheta and each one's weight, its share of the step's mean 1/r².
DD_FUNC int starStepSubsamples(DD_VEC3 toStar, DD_VEC3 d, DD_REAL ds, DD_REAL R, DD_OUT(DD_REAL) theta0,
                               DD_OUT(DD_REAL) dTheta, DD_OUT(DD_REAL) weight) {
    theta0 = 0.0;
    dTheta = 0.0;
    weight = 0.0;
    DD_REAL nearDistance = max(k_starNearSteps * ds, 2.0 * R);
    if (!(ds > 0.0) || dot(toStar, toStar) >= nearDistance * nearDistance) return 0;
    DD_REAL tc = dot(toStar, d);  // the closest approach, along d from the sample
    DD_VEC3 p = toStar - tc * d;
    DD_REAL b = max(sqrt(dot(p, p)), k_starMinImpact * R);
    // The step's ends, t0 = −ds/2 − tc and t1 = ds/2 − tc from the closest approach:
    // atan(t1/b) − atan(t0/b) = atan2(b (t1 − t0), b² + t0 t1), an angle in (0, π) without the
    // cancellation of two angles near ±π/2.
    DD_REAL t0 = -0.5 * ds - tc, t1 = 0.5 * ds - tc;
    DD_REAL angle = DD_ATAN2(b * ds, b * b + t0 * t1);
    int n = min(max(int(ceil(angle / k_starSubsampleAngle)), 1), 32);
    theta0 = DD_ATAN2(t0, b);
    dTheta = angle / DD_REAL(n);
    weight = dTheta / (b * ds);
    return n;
}

// The scattering angle of the sub-sample at θ (starStepSubsamples): μ = −sin θ, and 1 − μ, which
// near the forward peak (θ → −π/2) is cos²θ / (1 + μ), without the cancellation of 1 − μ there
// (the table's finest bins, optics/table_mu.glsl).
DD_FUNC DD_REAL starSubsampleMu(DD_REAL theta, DD_OUT(DD_REAL) oneMinusMu) {
    DD_REAL mu = -sin(theta);
    DD_REAL c = cos(theta);
    oneMinusMu = mu > 0.0 ? c * c / (1.0 + mu) : 1.0 - mu;
    return mu;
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

// The lit volume (issue 19; DESIGN.md "Where the model is evaluated"): the source baked at the
// voxel centres is interpolated trilinearly, which a star's 1/r² (and its own voxel's 3/R²) and
// the scattering angle close to it do not survive: a ray that passes closer than this many voxel
// edges of level 0 to a star of the pass is marched with the exact per-sample term instead, the
// whole ray (measured: docs/rendering.md "The lit volume"; the error of the log-linear
// interpolation of 1/r² across a voxel at r is about l²/(4r²), 0.4% at 8 voxels).
DD_CONST k_litStarZoneVoxels = 8.0;
// Likewise every ray's samples closer to the camera than this many voxel edges, where the
// scattering angle changes fastest from voxel to voxel (measured as the star zone).
DD_CONST k_litCameraZoneVoxels = 8.0;

// Whether the ray t ↦ t d from the camera (d a unit vector) meets, for t in [t0, t1], the ball of
// radius r around c (camera-relative): the rays of the lit volume's exact zones.
DD_FUNC bool rayMeetsBall(DD_VEC3 d, DD_REAL t0, DD_REAL t1, DD_VEC3 c, DD_REAL r) {
    DD_REAL tc = dot(c, d);
    DD_VEC3 q = c - tc * d;
    DD_REAL b2 = dot(q, q);
    if (b2 > r * r) return false;
    DD_REAL h = sqrt(r * r - b2);
    return tc + h >= t0 && tc - h <= t1;
}

// The voxel table's saturation: T(τ, μ)/τ falls as a voxel's dust thickens (its light saturates),
// 1/(1 + β τ) times its thin limit to a good approximation, β fitted to the table's scattered
// fraction (litSaturation). The lit volume stores the source per unit of dust with this factor
// taken out, and each sample puts it back at its own τ: across a wall of dense dust the stored
// value then stays near a straight line between voxel centres (without it a wall of τ 19 a voxel
// behind a star came out bluer than the star, B/R 1.31 against 1.1).
DD_FUNC DD_REAL litSaturation(DD_REAL beta, DD_REAL tau) { return 1.0 / (1.0 + beta * tau); }

// The object-space multiple scattering's source per unit of V-band scattering depth in one
// channel (render/multiple_scattering.h), toward the unit direction ω (to the camera), from the
// scattered light's fluence φ0 and flux vector φ1. Its radiance is taken as a Henyey-Greenstein
// lobe about φ1 with mean cosine m = |φ1|/φ0 (the two moments it has: our closure); the phase
// function is HG with g, and on the sphere the convolution of two zonal functions multiplies
// their Legendre coefficients (the Funk-Hecke theorem), HG's being g^l (Henyey & Greenstein
// 1941): the in-scattered light is the HG lobe of g·m about φ1,
//     j_c / σ_sct,c = φ0 (1 − G²) / (4π (1 + G² − 2 G μ)^{3/2}),  G = g m,  μ = ω·φ1/|φ1|.
// Its l = 0 and 1 terms are the exact (φ0 + 3g φ1·ω)/(4π), it is never negative and it integrates
// to φ0 over ω. The truncated series alone, its negative part cut where 3g|φ1| > φ0, made the
// sphere's outer layers, where the light streams outward, 11% too dark at τ = 5 (docs/accuracy.md).
DD_CONST k_inverseFourPi = 0.07957747154594767;
DD_CONST k_maxFluxRatio = 0.999;  // |φ1|/φ0 ≤ 1 for any radiance; rounding kept below 1
DD_FUNC DD_REAL multipleScatteringSource(DD_REAL phi0, DD_VEC3 phi1, DD_VEC3 towardCamera, DD_REAL g) {
    if (!(phi0 > 0.0)) return 0.0;
    DD_REAL flux = sqrt(dot(phi1, phi1));
    DD_REAL G = g * min(flux / phi0, k_maxFluxRatio);
    DD_REAL mu = flux > 0.0 ? dot(phi1, towardCamera) / flux : 0.0;
    DD_REAL q = 1.0 + G * G - 2.0 * G * mu;
    return phi0 * k_inverseFourPi * (1.0 - G * G) / (q * sqrt(q));
}

// The multiple scattering folded into the lit volume (bake.comp, issue 21): the march adds the
// lit volume's source as σ ds Ĵ'_c litSaturation(β k_c σ l) exp(−κ_c (D − σ(R − ds/2))), with the
// voxel sphere's front transmittance (its self-shielding is the table's), where the
// multiply-scattered source, a plain emissivity j_c = k_c σ m_c (m_c: multipleScatteringSource),
// takes T_c(D) · j_c · emissionStepWeight(κ_c, ds), κ_c = k_c σ / a. So the bake adds to Ĵ_c,
// before the saturation is taken out, k_c m_c times this factor at the voxel's own σ and the
// march's step h: the two agree exactly where σ is uniform and ds = h, and to first order in
// σ's change across a voxel elsewhere (≈ e^{−κR} · (1 + O(κ²h²/24)), so hardly in h).
DD_FUNC DD_REAL litMultipleFactor(DD_REAL kappa, DD_REAL R, DD_REAL h) {
    return emissionStepWeight(kappa, h) / h * exp(-kappa * (R - 0.5 * h));
}

// The baked log Ĵ (bake.comp) is stored relative to its bound, and no lower than this: e^−60 of
// the brightest source the bake can produce is black in any exposure.
DD_CONST k_litLogFloor = -60.0;
// The background's equirectangular coordinate (RenderScene::background) of a unit world
// direction d: u = 0.5 + atan2(x, −z)/(2π) (the centre column looks along −Z, wrapping around
// in longitude) and v = acos(y)/π from the zenith (+Y) at the top, both in [0, 1] with the
// texel centres at ((i + 0.5)/W, (j + 0.5)/H), as a GL_LINEAR texture samples them (REPEAT in
// u, CLAMP_TO_EDGE in v): the CPU's sampleBackground and the GPU's background.comp.
DD_CONST k_inverseTwoPi = 0.15915494309189535;  // 1/(2π)
DD_CONST k_inversePi = 0.31830988618379067;     // 1/π
DD_FUNC DD_VEC2 backgroundCoordinate(DD_VEC3 d) {
    return DD_VEC2(0.5 + DD_ATAN2(d.x, -d.z) * k_inverseTwoPi, acos(clamp(d.y, -1.0, 1.0)) * k_inversePi);
}

#endif
