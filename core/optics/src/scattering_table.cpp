#include "dustdome/optics/scattering_table.h"

#include "dustdome/base/format.h"
#include "dustdome/base/check.h"
#include "dustdome/base/error.h"
#include "dustdome/base/progress.h"
#include "dustdome/base/version.h"
#include "dustdome/optics/photon_walk.h"
#include "table_mu.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <numbers>

namespace dustdome::optics {

double TableGrid::tau(int row) const {
    if (tauCount == 1) return tauMin;
    return tauMin + (tauMax - tauMin) * double(row) / double(tauCount - 1);
}

double tableMuCoordinate(double mu, double edgeGap) {
    return table_mu::tableMuCoordinate(mu, 1.0 - mu, edgeGap);
}

TableMuStretchRange tableMuStretchRange(double edgeGap) {
    const double lo = table_mu::tableMuStretch(-1.0, 2.0, edgeGap);
    return {lo, 1.0 / (table_mu::tableMuStretch(1.0, 0.0, edgeGap) - lo)};
}

double tableMuAt(double u, double edgeGap) {
    if (!(u > 0.0)) return -1.0;
    if (u >= 1.0) return 1.0;
    // Bisection on the monotonic w(μ) over the unclamped range; 64 halvings reach the last bit.
    double lo = -1.0, hi = 1.0 - edgeGap;
    for (int i = 0; i < 64 && hi - lo > 0.0; ++i) {
        const double mid = 0.5 * (lo + hi);
        (tableMuCoordinate(mid, edgeGap) < u ? lo : hi) = mid;
    }
    return 0.5 * (lo + hi);
}

double TableGrid::muEdge(int k) const {
    if (k <= 0) return -1.0;
    if (k >= muBins) return 1.0;
    return tableMuAt(double(k) / muBins, muEdgeGap);
}

double TableGrid::muCentre(int bin) const { return tableMuAt((bin + 0.5) / muBins, muEdgeGap); }

double TableGrid::muCoordinate(double mu) const { return tableMuCoordinate(mu, muEdgeGap) * muBins - 0.5; }

TableGrid forwardPeakGrid(const TableGrid& asked, const PhaseFunction& phase) {
    // θ_e: the default's 0.07 rad, or where p(cos θ) falls to 0.9 p(1) if that is sooner. The
    // forward bin then averages p over at most a 10% fall (and its mean is within about 5% of
    // p there), while the bins outside the clamp keep 10% of θ each: the binning error of single
    // scattering in a thin g = 0.95 sphere is then within 0.8% for every p/R from 0.005 to 0.2, and
    // 0.9% at g = 0.999 (docs/optics.md "The forward peak", against 25% and 45× with θ_e = 0.07).
    const double thetaDefault = 2.0 * std::asin(std::sqrt(0.5 * k_tableMuEdgeGap));
    const double forward = phase.pdf(1.0);
    auto gapAt = [](double theta) { return 2.0 * std::sin(0.5 * theta) * std::sin(0.5 * theta); };
    auto fallen = [&](double theta) { return phase.pdf(1.0 - gapAt(theta)) < 0.9 * forward; };
    TableGrid grid = asked;
    if (!(forward > 0.0) || !fallen(thetaDefault)) return grid;
    double lo = 0.0, hi = thetaDefault;  // p(cos lo) ≥ 0.9 p(1) > p(cos hi)
    for (int i = 0; i < 60; ++i) {
        const double mid = 0.5 * (lo + hi);
        (fallen(mid) ? hi : lo) = mid;
    }
    // Floored at 1e-5 rad (1 − μ_e = 5e-11): a peak that narrow is a delta function to the
    // table, and the floor keeps the bins' count and ln(1 − μ) finite.
    const double theta = std::max(lo, 1e-5);
    grid.muEdgeGap = gapAt(theta);
    // The stretched coordinate's span grows by this (table_mu.glsl).
    const double widen = tableMuStretchRange(asked.muEdgeGap).invSpan / tableMuStretchRange(grid.muEdgeGap).invSpan;
    grid.muBins = int(std::ceil(asked.muBins * widen - 1e-9));
    return grid;
}

void TableGrid::validate() const {
    if (tauCount < 1 || tauCount > 1000000)
        throw Error("table grid: tau count " + std::to_string(tauCount) +
                    " must be between 1 and 1000000");
    if (muBins < 1 || muBins > 100000)
        throw Error("table grid: mu bins " + std::to_string(muBins) +
                    " must be between 1 and 100000");
    if (!(muEdgeGap >= 1e-11 && muEdgeGap <= k_tableMuEdgeGap))
        throw Error("table grid: mu edge gap " + exactNumber(muEdgeGap) + " must be between 1e-11 and " +
                    exactNumber(k_tableMuEdgeGap));
    if (!std::isfinite(tauMin) || !std::isfinite(tauMax) || tauMin < 0.0)
        throw Error("table grid: tau range [" + exactNumber(tauMin) + ", " + exactNumber(tauMax) +
                    "] must be finite and non-negative");
    if (tauCount == 1 ? tauMax < tauMin : tauMax <= tauMin)
        throw Error("table grid: tau max " + exactNumber(tauMax) + " must exceed tau min " +
                    exactNumber(tauMin));
}

void ScatteringTableParams::validate() const {
    if (!std::isfinite(albedo) || albedo < 0.0 || albedo > 1.0)
        throw Error("albedo " + exactNumber(albedo) + " must be between 0 and 1");
    if (!phase) throw Error("scattering table: no phase function given");
    grid.validate();
    if (photons < 1) throw Error("photon count must be at least 1");
}

std::string ScatteringTableParams::cacheKey() const {
    // Every input, exactly (%.17g round-trips doubles), and the code versions.
    return "dustdome-scattering-table;albedo=" + exactNumber(albedo) + ";phase=" + phase->cacheKey() +
           ";tau_count=" + std::to_string(grid.tauCount) + ";tau_min=" + exactNumber(grid.tauMin) +
           ";tau_max=" + exactNumber(grid.tauMax) + ";mu_bins=" + std::to_string(grid.muBins) +
           ";mu_grid=stretch(c=" + exactNumber(table_mu::k_tableMuLinear) +
           ",edge_gap=" + exactNumber(grid.muEdgeGap) + ")" +
           ";photons=" + std::to_string(photons) + ";seed=" + std::to_string(seed) +
           ";cache_code=" + std::to_string(k_cacheCodeVersion) +
           ";algorithm=" + std::to_string(k_scatteringTableAlgorithmVersion);
}

ScatteringTable::ScatteringTable(TableGrid grid, std::vector<float> values,
                                 std::vector<float> standardError)
    : m_grid(grid), m_values(std::move(values)), m_stdErr(std::move(standardError)) {
    DD_CHECK(m_values.size() == m_grid.size());
    DD_CHECK(m_stdErr.size() == m_grid.size());
}

double ScatteringTable::rowLookup(int row, double mu) const {
    const int n = m_grid.muBins;
    // Continuous bin coordinate with bin centres at integers.
    const double x = m_grid.muCoordinate(mu);
    if (x <= 0.0) return value(row, 0);
    if (x >= n - 1) return value(row, n - 1);
    const int k = int(x);
    const double f = x - k;
    return (1.0 - f) * value(row, k) + f * value(row, k + 1);
}

double ScatteringTable::lookup(double tau, double mu) const {
    if (!(tau > 0.0) || m_values.empty()) return 0.0;  // also NaN
    if (std::isnan(mu)) mu = 0.0;
    const TableGrid& g = m_grid;
    if (tau <= g.tauMin) {
        // Thin limit: S ∝ τ (shared/DESIGN.md, S → τ p(μ)/2π).
        return g.tauMin > 0.0 ? rowLookup(0, mu) * (tau / g.tauMin) : 0.0;
    }
    if (tau >= g.tauMax || g.tauCount == 1) return rowLookup(g.tauCount - 1, mu);
    const double y = (tau - g.tauMin) / (g.tauMax - g.tauMin) * (g.tauCount - 1);
    const int i = std::min(int(y), g.tauCount - 2);
    const double f = y - i;
    return (1.0 - f) * rowLookup(i, mu) + f * rowLookup(i + 1, mu);
}

double ScatteringTable::scatteredFraction(int row) const {
    double sum = 0.0;
    for (int k = 0; k < m_grid.muBins; ++k) sum += value(row, k) * m_grid.muBinWidth(k);
    // Inverse of the normalization S = B/(2πΔμ_k)/(2R/l).
    return sum * 2.0 * std::numbers::pi * k_voxelChord;
}

namespace {

// The voxel sphere, centred at the origin; the photon enters at (0, 0, −R) heading +z, so the
// emergence cosine against the entry direction d0 = +z is simply d_z.
struct VoxelSphere {
    double* sumW;   // per μ bin
    double* sumW2;  // per μ bin, for the standard error
    int muBins;
    double edgeGap;  // TableGrid::muEdgeGap

    bool outside(const detail::Vec3& p) const {
        return p.x * p.x + p.y * p.y + p.z * p.z >= k_voxelSphereRadius * k_voxelSphereRadius;
    }
    void exit(const detail::Vec3& d, double w) const {
        int k = int(tableMuCoordinate(d.z, edgeGap) * muBins);
        k = std::clamp(k, 0, muBins - 1);
        sumW[k] += w;
        sumW2[k] += w * w;
    }
};

// Traces `count` photons of one block into sumW/sumW2; returns the interactions.
template <class Phase>
std::uint64_t traceBlock(const Phase& phase, double albedo, double tau, std::uint64_t count,
                         detail::Rng& rng, VoxelSphere sphere) {
    const double sigmaExt = tau / albedo;  // σ_ext = σ_sct/a (shared/DESIGN.md), per voxel length
    const double chord = k_voxelChord;
    // Forced first interaction (Cashwell & Everett 1959; a standard unbiased variance
    // reduction): the unscattered fraction exp(−σ_ext 2R) is direct light, never tallied, so
    // every photon is made to interact inside the chord and carries the weight
    // P = 1 − exp(−σ_ext 2R) of those that do. Without it a thin voxel would waste nearly all
    // photons and its row would be noise.
    const double p = -std::expm1(-sigmaExt * chord);
    std::uint64_t interactions = 0;
    for (std::uint64_t i = 0; i < count; ++i) {
        // Truncated exponential on [0, 2R]: s = −ln(1 − uP)/σ_ext.
        // log1p only where 1 − uP would lose digits; it costs twice as much as log.
        const double x = rng.uniform() * p;
        const double s =
            std::min((p < 1e-3 ? -std::log1p(-x) : -std::log(1.0 - x)) / sigmaExt, chord);
        const detail::Vec3 pos{0.0, 0.0, -k_voxelSphereRadius + s};
        interactions += detail::walkPhoton(pos, detail::Vec3{0.0, 0.0, 1.0}, p, albedo, sigmaExt,
                                           phase, sphere, rng);
    }
    return interactions;
}

// Calls f with the concrete phase type so that the kernel's sample() calls are not virtual.
template <class F>
auto withConcretePhase(const PhaseFunction& phase, F&& f) {
    if (auto* hg = dynamic_cast<const HenyeyGreenstein*>(&phase)) return f(*hg);
    if (auto* tab = dynamic_cast<const TabulatedPhaseFunction*>(&phase)) return f(*tab);
    struct Virtual {
        const PhaseFunction& p;
        double sample(double xi) const { return p.sampleMu(xi); }
    };
    return f(Virtual{phase});
}

}  // namespace

ScatteringTable computeScatteringTable(const ScatteringTableParams& params,
                                       ScatteringTableStats* stats, Progress* progress) {
    params.validate();
    const auto start = std::chrono::steady_clock::now();
    const TableGrid grid = params.grid;
    const std::size_t bins = std::size_t(grid.muBins);
    const std::uint64_t blocksPerRow = (params.photons + k_photonsPerBlock - 1) / k_photonsPerBlock;
    // A task traces up to k_blocksPerTask consecutive blocks of one row, in block order, into its
    // own tally; a row's tasks are then summed in task order. The floating-point sums therefore
    // never depend on which thread ran what, and memory stays at one tally per task.
    const std::uint64_t tasksPerRow = (blocksPerRow + k_blocksPerTask - 1) / k_blocksPerTask;
    const std::size_t rows = std::size_t(grid.tauCount);
    // Rows go in batches so that the tallies stay below ~32 MB whatever the photon count.
    const std::size_t maxSlots = std::size_t(1) << 21;
    const std::size_t rowsPerBatch =
        std::max<std::size_t>(1, maxSlots / std::max<std::size_t>(1, tasksPerRow * bins));

    std::vector<float> values(grid.size()), stdErr(grid.size());
    std::uint64_t totalInteractions = 0;
    // Normalization (shared/DESIGN.md): S = B/(2πΔμ_k)/(2R/l), B the weight per photon.
    const double n = double(params.photons);
    std::vector<double> norm(bins);
    for (std::size_t k = 0; k < bins; ++k)
        norm[k] = 1.0 / (n * 2.0 * std::numbers::pi * grid.muBinWidth(int(k)) * k_voxelChord);

    withConcretePhase(*params.phase, [&](const auto& phase) {
        for (std::size_t batch0 = 0; batch0 < rows; batch0 += rowsPerBatch) {
            const std::size_t batchRows = std::min(rowsPerBatch, rows - batch0);
            const std::size_t tasks = batchRows * tasksPerRow;
            std::vector<double> sumW(tasks * bins, 0.0), sumW2(tasks * bins, 0.0);
            std::vector<std::uint64_t> interactions(tasks, 0);
            std::vector<std::atomic<std::uint64_t>> rowTasksDone(batchRows);
            tbb::parallel_for(std::size_t(0), tasks, [&](std::size_t task) {
                const std::size_t localRow = task / tasksPerRow;
                const std::size_t row = batch0 + localRow;
                const double tau = grid.tau(int(row));
                // No scattering at τ = 0, and none at a = 0 (every interaction absorbs).
                if (tau > 0.0 && params.albedo > 0.0) {
                    VoxelSphere sphere{&sumW[task * bins], &sumW2[task * bins], grid.muBins, grid.muEdgeGap};
                    const std::uint64_t firstBlock = (task % tasksPerRow) * k_blocksPerTask;
                    const std::uint64_t lastBlock =
                        std::min(blocksPerRow, firstBlock + k_blocksPerTask);
                    for (std::uint64_t block = firstBlock; block < lastBlock; ++block) {
                        const std::uint64_t first = block * k_photonsPerBlock;
                        const std::uint64_t count =
                            std::min<std::uint64_t>(k_photonsPerBlock, params.photons - first);
                        detail::Rng rng(params.seed, row, block);
                        interactions[task] +=
                            traceBlock(phase, params.albedo, tau, count, rng, sphere);
                    }
                }
                if (progress && ++rowTasksDone[localRow] == tasksPerRow) progress->advance(1);
            });
            for (std::size_t r = 0; r < batchRows; ++r) {
                for (std::size_t k = 0; k < bins; ++k) {
                    double w = 0.0, w2 = 0.0;
                    for (std::uint64_t t = 0; t < tasksPerRow; ++t) {
                        const std::size_t slot = (r * tasksPerRow + t) * bins + k;
                        w += sumW[slot];
                        w2 += sumW2[slot];
                    }
                    // Standard error of the mean of the per-photon tallies: sqrt((⟨w²⟩ −
                    // ⟨w⟩²)/N).
                    const double mean = w / n;
                    const double var = std::max(0.0, w2 / n - mean * mean);
                    const std::size_t out = (batch0 + r) * bins + k;
                    values[out] = float(w * norm[k]);
                    stdErr[out] = float(std::sqrt(var / n) * n * norm[k]);
                }
            }
            for (std::uint64_t i : interactions) totalInteractions += i;
        }
    });

    if (stats) {
        stats->photons = params.photons * rows;
        stats->interactions = totalInteractions;
        stats->seconds =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    }
    return ScatteringTable(grid, std::move(values), std::move(stdErr));
}

}  // namespace dustdome::optics
