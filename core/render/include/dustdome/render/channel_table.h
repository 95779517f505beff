#pragma once
// The scattering table as the GPU ray-caster reads it: all three channels' S(k_c τ_V, μ) on one
// uniform grid in the V-band voxel depth τ_V, so that a sample finds its row with one multiply
// (march.comp) instead of a search through every channel's nodes.
#include "dustdome/optics/scattering_table.h"

#include <array>
#include <vector>

namespace dustdome::render {

struct ChannelTable {
    int rows = 0;        // rows j = 0 … rows − 1 at τ_V = j · step
    int muBins = 0;      // the source's μ bins, unchanged
    double muEdgeGap = optics::k_tableMuEdgeGap;  // the source's μ clamp (TableGrid::muEdgeGap)
    double step = 1.0;   // row spacing in τ_V
    // RGBA per (row, bin), row-major; rgb: T_c(τ_V, μ_b) = S(k_c τ_V, μ_b), a: 0.
    std::vector<float> rgba;
    // The error of linear interpolation between rows against ScatteringTable::lookup, found
    // exactly: the interpolant's error is piecewise linear and zero at the rows, so its extremes
    // lie at the source's nodes τ_V = τ_i / k_c, where it is evaluated. maxError: the largest,
    // over the table's largest value. maxErrorInStandardErrors: the largest in units of that
    // entry's Monte-Carlo standard error (standardErrorTable; the resampling smooths the table's
    // noise: its kinks between rows are mostly noise). With bilinear interpolation on both sides,
    // |T_c − S| ≤ maxErrorInStandardErrors · σ holds at every (τ_V, μ), σ interpolated alike.
    double maxError = 0.0;
    double maxErrorInStandardErrors = 0.0;

    // T_c at any τ_V ≥ 0 and bin, interpolated as GL_LINEAR does between rows (the last row
    // beyond the grid): for tests and the error estimate.
    double value(double tauV, int bin, int channel) const;
    // T_c(τ_V, μ), bilinear as march.comp's texture fetch: linear in μ between bin centres and
    // constant in the outer half-bins (as ScatteringTable::lookup).
    double lookup(double tauV, double mu, int channel) const;
};

// The table's Monte-Carlo standard errors as a table (values: σ; its own errors: 0). An entry
// that no photon reached (S = 0, σ = 0) gets its row's smallest non-zero σ Δμ divided by its own
// Δμ (the bins are unequal), about one photon's weight: a count of zero is uncertain by about one.
optics::ScatteringTable standardErrorTable(const optics::ScatteringTable& table);

// Rows per finest node spacing: the grid's step is h / (k_max · subdivision), h the source's row
// spacing, unless maxRows forces it coarser. The grid reaches τ_max / k_min, beyond which every
// channel uses the source's last row (lookup's saturation), so clamping to the last row is exact.
inline constexpr int k_channelTableSubdivision = 4;

// Throws dustdome::Error for a non-positive or non-finite extinction ratio, or maxRows < 2.
ChannelTable makeChannelTable(const optics::ScatteringTable& table, const std::array<double, 3>& k,
                              int maxRows, int subdivision = k_channelTableSubdivision);

}  // namespace dustdome::render
