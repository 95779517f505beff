// The μ grid of the voxel scattering table (issue 21 item 4), shared by the table's tally and
// lookups in C++ (optics/scattering_table.cpp, render/channel_table.cpp: double) and by the GPU's
// fetch (render/star_light.glsl: float), so that a bin means the same on both sides.
//
// The bins are uniform in the stretched coordinate
//     w(μ) = c μ − ½ ln(1 − μ),   μ clamped to [−1, μ_e],
// which is nearly linear in μ over the backward hemisphere (dw/dμ = c + 1/(2(1 − μ)), between
// c + ¼ and c + ½) and logarithmic in the scattering angle θ towards μ = +1 (−½ ln(1 − cos θ)
// = −ln θ + ½ ln 2 + O(θ²)): the bins near the forward peak of a Henyey-Greenstein phase function
// have a constant relative width in θ, which its θ^-3 fall-off needs (for θ ≫ 1 − g,
// p ∝ (1 − g)/θ³; Henyey & Greenstein 1941). With 72 equal bins in μ the forward bin was 13.5°
// wide and held the whole peak of g = 0.999 (issue 21: 95× too bright at p/R = 0.1). Inside θ_e
// (the clamp) the forward bin holds the rest of the peak.
//
// Only the forward side is refined: forward-peaked dust (g > 0) is what nebulae have, and finer
// bins where the phase function is small would hold too few Monte-Carlo photons (a backward
// refinement made a g = 0.6 table's backward bins 40× noisier, measured: docs/optics.md).
#ifndef DUSTDOME_OPTICS_TABLE_MU
#define DUSTDOME_OPTICS_TABLE_MU
#include "common/shared.glsl"

// c: the linear part. With the default 72 bins, w spans 7.32 in steps of 0.102: the backward
// bins are Δμ ≈ 0.045, the forward ones 10% of θ wide; the binning error of exact single
// scattering in a thin sphere is then ≤ 0.6% for 0.6 ≤ g ≤ 0.999 at p/R ≥ 0.1 (docs/optics.md),
// and no bin of a g = 0.6 table gets a smaller share of the photons than with equal bins.
DD_CONST k_tableMuLinear = 2.0;
// μ_e = cos θ_e: the clamp, given as its gap 1 − μ_e = 2 sin²(θ_e/2) (a table's TableGrid::muEdgeGap,
// the GPU's u_tableMuEdgeGap). θ_e = 0.07 rad (4°, optics::k_tableMuEdgeGap) unless the phase
// function's forward peak is narrower (optics::forwardPeakGrid): the forward bin then ends at
// 4.4°, so a ray whose scattering angle stays above 5.7° (p/R = 0.1 from outside) never
// interpolates towards it, and finer bins would hold too few photons for a g ≤ 0.77 table to be
// smooth. At higher g the peak's core, 0.27 (1 − g)/√g wide, is narrower than 4°, and the forward
// bin's mean over it was up to 25% above the phase function a ray passing within p/R = 0.1 of the
// star sees (g = 0.95: docs/optics.md "The forward peak").

// w(μ) (see above), with the clamp's gap. The caller passes 1 − μ too, computed without
// cancellation where it can (the GPU's float: star_light.glsl), since w depends on ln(1 − μ).
DD_FUNC DD_REAL tableMuStretch(DD_REAL mu, DD_REAL oneMinusMu, DD_REAL edgeGap) {
    return k_tableMuLinear * clamp(mu, -1.0, 1.0 - edgeGap) - 0.5 * log(clamp(oneMinusMu, edgeGap, 2.0));
}

// The table coordinate u ∈ [0, 1] of μ: bin k of n covers u ∈ [k/n, (k+1)/n), so that u is also
// the GL texture coordinate whose texel centres are the bin centres (GL_LINEAR between them and
// CLAMP_TO_EDGE in the outer half-bins, as ScatteringTable::lookup). lo = w(−1) and invSpan =
// 1 / (w(+1) − w(−1)) depend on the grid alone: the GPU takes them as uniforms (star_light.glsl),
// computed once by tableMuCoordinate's own terms (optics::tableMuStretchRange).
DD_FUNC DD_REAL tableMuCoordinateIn(DD_REAL mu, DD_REAL oneMinusMu, DD_REAL edgeGap, DD_REAL lo, DD_REAL invSpan) {
    return (tableMuStretch(mu, oneMinusMu, edgeGap) - lo) * invSpan;
}

DD_FUNC DD_REAL tableMuCoordinate(DD_REAL mu, DD_REAL oneMinusMu, DD_REAL edgeGap) {
    DD_REAL lo = tableMuStretch(-1.0, 2.0, edgeGap);
    return tableMuCoordinateIn(mu, oneMinusMu, edgeGap, lo, 1.0 / (tableMuStretch(1.0, 0.0, edgeGap) - lo));
}
#endif
