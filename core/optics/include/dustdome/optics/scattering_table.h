#pragma once
// The Monte-Carlo voxel scattering table of paper 000 (section 4.1 and appendix), with the
// corrections of shared/DESIGN.md ("Monte-Carlo voxel table", "Table normalization"):
//
// A voxel of edge l is a sphere of equal volume, R = l (3/4π)^{1/3}. A photon enters on the
// surface heading for the centre. Free paths use σ_ext = σ_sct/a and each interaction multiplies
// the weight by a; low weights end by Russian roulette. Photons that leave unscattered are
// direct light and are not tallied. B[k] is the weight per photon leaving in μ-bin k; the table
// stores the scattering emissivity per unit length
//     S(τ, μ_k) = B[k] / (2π Δμ_k) / (2R/l),
// whose optically thin limit is single scattering, S → τ p(μ)/(2π).
// τ is the voxel's scattering depth per voxel length l (σ_sct l); the optical depth along the full
// chord 2R is (τ/a)(2R/l).
#include "dustdome/base/generation.h"
#include "dustdome/optics/phase_function.h"

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace dustdome {
class Progress;
}

namespace dustdome::optics {

// The gap 1 − μ_e of the μ grid's forward clamp, θ_e = 0.07 rad: 2 sin²(0.035) (optics/table_mu.glsl;
// forwardPeakGrid narrows it for a phase function whose peak is narrower).
inline constexpr double k_tableMuEdgeGap = 0.0024489997467204;

// The table coordinate u ∈ [0, 1] of μ (optics/table_mu.glsl, the one definition shared with the
// GPU's fetch) on a grid whose clamp has the gap edgeGap: bin k of n covers u ∈ [k/n, (k+1)/n).
// NaN gives NaN.
double tableMuCoordinate(double mu, double edgeGap = k_tableMuEdgeGap);
// Its inverse: the μ at coordinate u ∈ [0, 1] (u outside is clamped).
double tableMuAt(double u, double edgeGap = k_tableMuEdgeGap);
// The stretched coordinate's value at μ = −1 and the inverse of its span to μ = +1 on a grid with
// this clamp: the terms of tableMuCoordinate that depend on the grid alone, for the GPU's fetch,
// which takes them as uniforms (table_mu.glsl tableMuCoordinateIn).
struct TableMuStretchRange {
    double lo, invSpan;
};
TableMuStretchRange tableMuStretchRange(double edgeGap);

// R/l for the voxel sphere of equal volume: (3/4π)^{1/3} ≈ 0.6204.
inline constexpr double k_voxelSphereRadius = 0.62035049089940001;
// The chord through the centre in voxel lengths, 2R/l ≈ 1.2407.
inline constexpr double k_voxelChord = 2.0 * k_voxelSphereRadius;

struct TableGrid {
    int tauCount = 1000;  // rows τ_i = τ_min + i (τ_max − τ_min)/(tauCount − 1); one row: τ_min
    double tauMin = 0.0;
    double tauMax = 10.0;
    // Bins from μ = −1 to +1, uniform in the stretched coordinate of optics/table_mu.glsl
    // (tableMuCoordinate): Δμ ≈ 0.045 backwards, 10% of θ wide towards μ = +1 (issue 21 item 4).
    int muBins = 72;
    // 1 − μ_e of the forward clamp (table_mu.glsl): the default, or narrower for a sharper
    // forward peak (forwardPeakGrid).
    double muEdgeGap = k_tableMuEdgeGap;

    double tau(int row) const;
    // The lower edge of bin k (k = 0 … muBins; muEdge(0) = −1, muEdge(muBins) = +1).
    double muEdge(int k) const;
    double muBinWidth(int bin) const { return muEdge(bin + 1) - muEdge(bin); }
    // The bin's centre in the table coordinate (where lookup returns the stored value).
    double muCentre(int bin) const;
    // The continuous bin coordinate of μ, with the bin centres at integers.
    double muCoordinate(double mu) const;
    std::size_t size() const { return std::size_t(tauCount) * std::size_t(muBins); }
    // Throws dustdome::Error naming the bad field.
    void validate() const;
};

// The grid a table of this phase function needs (issue 21 item 4; docs/optics.md "The forward
// peak"): `asked` with the forward clamp θ_e narrowed from 0.07 rad to where the phase function
// has fallen to 0.9 of its forward value (HG: 0.27 (1 − g)/√g, below 0.07 from g ≈ 0.77), and the
// μ bins raised in proportion to the stretched coordinate's longer span, so that every bin
// keeps the default grid's width in it (g = 0.95: 88 bins for 72 asked; g = 0.999: 127).
// A phase function whose forward peak is 4° or wider gets `asked` unchanged.
TableGrid forwardPeakGrid(const TableGrid& asked, const PhaseFunction& phase);

struct ScatteringTableParams {
    double albedo = 0.6;  // paper 000 section 4.1: a = 0.6, g = 0.6 for interstellar dust
    std::shared_ptr<const PhaseFunction> phase = std::make_shared<HenyeyGreenstein>(0.6);
    TableGrid grid;
    std::uint64_t photons = 100000;  // per τ row (the default table in ~7 s on 2 cores)
    std::uint64_t seed = 1;

    // Throws dustdome::Error naming the bad parameter.
    void validate() const;
    // Every input that changes the result, including the code versions, as text (the cache
    // stores it in full and checks it on load).
    std::string cacheKey() const;
};

class ScatteringTable {
public:
    ScatteringTable() = default;
    // values and standardError: grid.size() entries, row-major (τ rows, μ bins).
    ScatteringTable(TableGrid grid, std::vector<float> values, std::vector<float> standardError);

    const TableGrid& grid() const { return m_grid; }
    // S at row i (τ_i) and bin k (centre μ_k).
    double value(int row, int bin) const { return double(m_values[index(row, bin)]); }
    // The Monte-Carlo standard error of value(row, bin) (0 where no photon contributed).
    double standardError(int row, int bin) const { return double(m_stdErr[index(row, bin)]); }
    std::span<const float> values() const { return m_values; }
    std::span<const float> standardErrors() const { return m_stdErr; }

    // S(τ, μ), bilinear: linear in τ between rows and linear in the table coordinate
    // tableMuCoordinate(μ) between bin centres (constant in the outer half-bins), as a GL_LINEAR
    // texture lookup at texel centres gives.
    // Outside the grid, chosen to be finite and physical (docs/optics.md):
    //  - τ > τ_max: the last row. A voxel that dense is opaque; the light it scatters per unit
    //    incident flux saturates (it reflects like a semi-infinite medium), so S stops changing.
    //  - τ < τ_min: S(τ_min) τ/τ_min, the thin limit's proportionality to τ.
    //  - τ ≤ 0 or NaN: 0. μ is clamped to [−1, 1].
    double lookup(double tau, double mu) const;

    // The total fraction of the incident light scattered out in row i, Σ_k B[k] = Σ_k S 2πΔμ_k 2R/l.
    double scatteredFraction(int row) const;

    // Changes with every new table, copy or assignment (base/generation.h): the GPU's key.
    std::uint64_t generation() const { return m_generation.value(); }

private:
    std::size_t index(int row, int bin) const {
        return std::size_t(row) * std::size_t(m_grid.muBins) + std::size_t(bin);
    }
    double rowLookup(int row, double mu) const;

    TableGrid m_grid;
    std::vector<float> m_values;
    std::vector<float> m_stdErr;
    Generation m_generation;
};

struct ScatteringTableStats {
    std::uint64_t photons = 0;       // photons traced (all rows)
    std::uint64_t interactions = 0;  // scattering events (all rows)
    double seconds = 0.0;            // wall time of the computation
};

// Runs the simulation on the calling thread's TBB arena (all its threads). The result depends
// only on params, never on the thread count: photons are split into fixed blocks of
// k_photonsPerBlock, each with its own RNG stream seeded from (seed, row, block), and blocks are
// summed in order. progress, if given, advances by one per τ row.
inline constexpr std::uint64_t k_photonsPerBlock = 4096;
// Blocks traced in sequence by one task (a unit of parallel work).
inline constexpr std::uint64_t k_blocksPerTask = 8;
ScatteringTable computeScatteringTable(const ScatteringTableParams& params,
                                       ScatteringTableStats* stats = nullptr,
                                       Progress* progress = nullptr);

// Bumped whenever computeScatteringTable's results change for the same params (part of the cache
// key, together with dustdome::k_cacheCodeVersion).
// 2: the μ bins are uniform in optics/table_mu.glsl's stretched coordinate, no longer in μ (issue
// 21 item 4); a cached table of version 1 has another meaning per bin and is refused.
inline constexpr int k_scatteringTableAlgorithmVersion = 2;

}  // namespace dustdome::optics
