#include "dustdome/render/multiple_scattering.h"

#include "dustdome/base/check.h"
#include "dustdome/base/error.h"
#include "dustdome/optics/photon_walk.h"
#include "dustdome/render/render_scene.h"
#include "dustdome/volumes/pyramid.h"
#include "march_shared.h"

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <glm/geometric.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <optional>

namespace dustdome::render {

void MultipleScatteringParams::validate() const {
    if (photons == 0) throw Error("multiple scattering: photons must be positive");
    if (maxGridEdge < 2) throw Error("multiple scattering: maxGridEdge " + std::to_string(maxGridEdge) + " must be at least 2");
}

namespace {

using optics::detail::Rng;
using optics::detail::Vec3;

// Photons per random stream (a block is one unit of parallel work): a multiple of 3, so that
// every block gives each channel the same number of hero photons (below).
constexpr std::uint64_t k_photonsPerBlock = 4095;

// The tally grid: the V-band extinction per cell, and per channel its fixed-point unit.
// Per cell and channel the sums of w ℓ ω (x, y, z) and w ℓ are integers: exact and associative,
// so each thread adds into its own copy and the copies' total does not depend on which thread
// traced which block (an atomic add per cell crossed cost half the walk on 2 cores).
struct Tally {
    volumes::GridDims n;
    glm::dvec3 origin{0.0}, voxel{1.0};
    std::vector<double> kappa;  // σ / a per pc: the V band's extinction; channel c's is k_c times it

    std::size_t cell(int i, int j, int k) const {
        return std::size_t(i) + std::size_t(n.nx) * (std::size_t(j) + std::size_t(n.ny) * std::size_t(k));
    }
};

// x rounded to the nearest integer (ties to even) for |x| < 2^51: adding and subtracting 1.5·2^52
// leaves no fraction bits (the default rounding mode rounds the sum). std::llround is a library
// call; this is two additions, and the rounding is unbiased either way.
inline std::int64_t roundToInteger(double x) {
    constexpr double k_shift = 6755399441055744.0;  // 1.5 · 2^52
    return static_cast<std::int64_t>((x + k_shift) - k_shift);
}

// One thread's sums: 4 per cell per channel.
struct Sums {
    std::array<std::vector<std::int64_t>, 3> values;
    void add(std::size_t channel, std::size_t c, double q, const Vec3& d) {
        std::int64_t* v = values[channel].data() + 4 * c;
        v[0] += roundToInteger(q * d.x);
        v[1] += roundToInteger(q * d.y);
        v[2] += roundToInteger(q * d.z);
        v[3] += roundToInteger(q);
    }
};

// Follows a path from pos (inside the grid's box or on its surface) along the unit direction d
// through the piecewise-constant V-band extinction, cell by cell (Amanatides & Woo 1987, "A fast
// voxel traversal algorithm for ray tracing"), until it has crossed the V-band optical depth tau
// (a collision: pos moves there, true) or leaves the box (false). deposit(cell, length, depth,
// dTau) is called for each cell crossed, with the track length in it, the depth crossed before
// it and its own depth; `crossed`, if given, receives the depth crossed (with tau = ∞: the
// path's whole depth to the box's edge).
template <class Deposit>
bool track(const Tally& t, Vec3& pos, const Vec3& d, double tau, std::uint64_t& steps, Deposit&& deposit,
           double* crossed = nullptr) {
    const double p[3] = {pos.x - t.origin.x, pos.y - t.origin.y, pos.z - t.origin.z};
    const double dir[3] = {d.x, d.y, d.z};
    const double vs[3] = {t.voxel.x, t.voxel.y, t.voxel.z};
    const int n[3] = {t.n.nx, t.n.ny, t.n.nz};
    int cell[3], step[3];
    double tMax[3], tDelta[3];
    for (int a = 0; a < 3; ++a) {
        cell[a] = std::clamp(int(std::floor(p[a] / vs[a])), 0, n[a] - 1);
        if (dir[a] > 0.0) {
            step[a] = 1;
            tMax[a] = ((cell[a] + 1) * vs[a] - p[a]) / dir[a];
            tDelta[a] = vs[a] / dir[a];
        } else if (dir[a] < 0.0) {
            step[a] = -1;
            tMax[a] = (cell[a] * vs[a] - p[a]) / dir[a];
            tDelta[a] = -vs[a] / dir[a];
        } else {
            step[a] = 0;
            tMax[a] = tDelta[a] = std::numeric_limits<double>::infinity();
        }
        tMax[a] = std::max(tMax[a], 0.0);
    }
    double tNow = 0.0, depth = 0.0;
    for (;;) {
        ++steps;
        const int axis = tMax[0] < tMax[1] ? (tMax[0] < tMax[2] ? 0 : 2) : (tMax[1] < tMax[2] ? 1 : 2);
        const std::size_t c = t.cell(cell[0], cell[1], cell[2]);
        const double kappa = t.kappa[c];
        const double seg = tMax[axis] - tNow;
        const double dTau = kappa * seg;
        if (kappa > 0.0 && dTau >= tau) {
            const double s = tau / kappa;
            deposit(c, s, depth, tau);
            tNow += s;
            pos = {pos.x + tNow * d.x, pos.y + tNow * d.y, pos.z + tNow * d.z};
            if (crossed) *crossed = depth + tau;
            return true;
        }
        if (seg > 0.0) deposit(c, seg, depth, dTau);
        tau -= dTau;
        depth += dTau;
        tNow = tMax[axis];
        cell[axis] += step[axis];
        if (cell[axis] < 0 || cell[axis] >= n[axis]) {
            if (crossed) *crossed = depth;
            return false;
        }
        tMax[axis] += tDelta[axis];
    }
}

// An isotropic direction (the star's emission): μ uniform in [−1, 1], azimuth uniform.
Vec3 isotropic(Rng& rng) {
    const double z = 2.0 * rng.uniform() - 1.0;
    const double phi = 2.0 * 3.14159265358979323846 * rng.uniform();
    const double s = std::sqrt(std::max(0.0, 1.0 - z * z));
    return {s * std::cos(phi), s * std::sin(phi), z};
}

// The 2-point Gauss-Legendre nodes on [0, 1]: (1 ∓ 1/√3)/2.
constexpr double k_gaussNode0 = 0.21132486540518711775, k_gaussNode1 = 0.78867513459481288225;
// The largest (k_max − k_min) × depth of a track tallied by its midpoint alone (deposit, below).
constexpr double k_midpointSpread = 0.05;

struct Job {
    std::size_t star;
    std::uint64_t block;
};

// One photon carries the three channels along one path (hero-wavelength sampling, Wilkie,
// Nawaz, Droske, Weidlich & Hanika, "Hero Wavelength Spectral Sampling", EGSR 2014): photon i of
// a block samples its free paths with channel h = i mod 3's extinction (the hero), and each
// channel c weighs the path by the balance heuristic over the three channels' sampling
// densities (Veach 1997, "Robust Monte Carlo Methods for Light Transport Simulation", eq. 9.10,
// with equal sample counts), f_c / ((p_0 + p_1 + p_2)/3): unbiased for every channel, its weight
// at most 3 times its own walk's, and the channels' noise correlated, since they share the paths
// (independent walks per channel left coloured blotches where the light is faint).
// Every channel's extinction is k_c times the V band's (paper 000 section 5), so a path prefix
// of n collisions that has crossed the V-band extinction depth D has the density
// p_c ∝ k_c^n e^{−k_c D} / F_c in channel c, F_c = 1 − e^{−k_c T} the forced first collision's
// normalization over the entry path's depth T, the factors the channels share left out; f_c is
// p_c F_c times the starting weight and a^n. The prefix's channel weights are
//     W_c = w_c a^n · 3 F_c e^{L_c} / Σ_j e^{L_j},   L_j = n ln k_j − k_j D − ln F_j.
struct HeroPath {
    std::array<double, 3> logK{}, logF{}, F{}, k{};
    int collisions = 0;
    double depth = 0.0;  // D: the V-band extinction depth crossed since the entry

    // The ratios W_c / (w_c a^n) at the depth D + extra: e^{L_c − L_top} for the largest L_top
    // (which is 1, so two exponentials).
    std::array<double, 3> ratios(double extra) const {
        const double D = depth + extra;
        double L[3];
        std::size_t top = 0;
        for (std::size_t c = 0; c < 3; ++c) {
            L[c] = collisions * logK[c] - k[c] * D - logF[c];
            if (L[c] > L[top]) top = c;
        }
        double e[3], sum = 0.0;
        for (std::size_t c = 0; c < 3; ++c) sum += e[c] = c == top ? 1.0 : std::exp(L[c] - L[top]);
        const double scale = 3.0 / sum;
        return {scale * F[0] * e[0], scale * F[1] * e[1], scale * F[2] * e[2]};
    }
};

}  // namespace

namespace {

// What every star's walk shares: the tally grid, the first pyramid level with every edge ≤
// maxGridEdge, from the scene's pyramid or, when it has too few levels, a pyramid built here from
// its level 0, and the channels' optics.
struct Walk {
    const volumes::DustGrid* level = nullptr;
    std::unique_ptr<volumes::DustPyramid> own;
    Tally t;
    double cellVolume = 1.0, minEdge = 1.0, a = 1.0, kSpread = 0.0;
    std::array<double, 3> k{};
    // Level 0's voxels: the voxel table's (the first collision's voxel, traceStar).
    glm::dvec3 fineOrigin{0.0}, fineVoxel{1.0};
};

std::unique_ptr<Walk> makeWalk(const RenderScene& scene, const MultipleScatteringParams& params) {
    params.validate();
    DD_CHECK(scene.dust != nullptr);
    auto w = std::make_unique<Walk>();
    // The tally grid from the scene's pyramid or, when it has too few levels, a pyramid built here
    // from its level 0.
    const volumes::DustGrid& top = scene.dust->level(0);
    const int tallyLevel = multipleScatteringTallyLevel(top.dims(), params.maxGridEdge);
    if (tallyLevel < scene.dust->levelCount()) {
        w->level = &scene.dust->level(tallyLevel);
    } else {
        w->own = std::make_unique<volumes::DustPyramid>(top, tallyLevel + 1, volumes::MemoryBudget::system());
        w->level = &w->own->level(tallyLevel);
    }
    const volumes::DustGrid& level = *w->level;
    const RenderOptics& o = scene.optics;
    w->a = std::max(o.albedo, march::k_minAlbedo);
    w->k = {o.extinctionRatio.r, o.extinctionRatio.g, o.extinctionRatio.b};
    w->kSpread = std::max({w->k[0], w->k[1], w->k[2]}) - std::min({w->k[0], w->k[1], w->k[2]});
    w->cellVolume = level.voxelSize().x * level.voxelSize().y * level.voxelSize().z;
    w->minEdge = std::min({level.voxelSize().x, level.voxelSize().y, level.voxelSize().z});
    w->fineOrigin = scene.dust->level(0).box().origin;
    w->fineVoxel = scene.dust->level(0).voxelSize();
    Tally& t = w->t;
    t.n = level.dims();
    t.origin = level.box().origin;
    t.voxel = level.voxelSize();
    t.kappa.resize(level.values().size());
    for (std::size_t i = 0; i < t.kappa.size(); ++i) {
        const double v = double(level.values()[i]);
        t.kappa[i] = std::isfinite(v) && v > 0.0 ? o.densityScale * v / w->a : 0.0;  // τ_opt = τ_sct / a
    }
    return w;
}

// Per channel, a bound of march_shared.glsl's multipleScatteringSource over the grid's trilinear
// interpolant and every direction (MultipleScattering::maxSource).
double maxSource(const volumes::Grid<glm::vec4>& g, double meanCosine) {
    double phi0 = 0.0, ratio = 0.0;
    for (const glm::vec4& v : g.values())
        if (v.w > 0.0f) {
            phi0 = std::max(phi0, double(v.w));
            ratio = std::max(ratio, double(glm::length(glm::vec3(v))) / double(v.w));
        }
    const double G = std::abs(meanCosine) * std::min(ratio, march::k_maxFluxRatio);
    return phi0 * march::k_inverseFourPi * (1.0 + G) / ((1.0 - G) * (1.0 - G));
}

// Star `starIndex`'s photons, `blocks` blocks of k_photonsPerBlock, each starting with 1/N in every
// channel (N the star's photons): its solution for Φ_c = 1, stats added to.
MultipleScattering traceStar(const Walk& walk, const RenderScene& scene, std::size_t starIndex, std::uint64_t blocks,
                             const optics::PhaseFunction& phase, const MultipleScatteringParams& params,
                             MultipleScatteringStats& stats) {
    const volumes::DustGrid* level = walk.level;
    const Tally& t = walk.t;
    const double a = walk.a, kSpread = walk.kSpread;
    const std::array<double, 3>& k = walk.k;
    const glm::dvec3 fineOrigin = walk.fineOrigin, fineVoxel = walk.fineVoxel;
    const volumes::GridDims& n = t.n;
    MultipleScattering out;
    out.g = phase.meanCosine();
    const double unit = 1.0 / double(blocks * k_photonsPerBlock);
    const Job job0{starIndex, 0};
    // A deposit of the largest channel weight (at most 3 times the starting weight, HeroPath)
    // over the smallest cell edge is 2^32 units: rounding costs 2^-33 of it, and ~10^9 such
    // deposits fit in one cell's int64.
    const double quantum = 3.0 * unit * walk.minEdge * 0x1.0p-32;

    std::atomic<std::uint64_t> photons{0}, interactions{0}, cellSteps{0};
    tbb::enumerable_thread_specific<Sums> threadSums([&] {
        Sums s;
        for (auto& v : s.values) v.assign(4 * level->values().size(), 0);
        return s;
    });
    auto noDeposit = [](std::size_t, double, double, double) {};
    tbb::parallel_for(tbb::blocked_range<std::uint64_t>(0, blocks, 1), [&](const tbb::blocked_range<std::uint64_t>& r) {
        for (std::uint64_t b = r.begin(); b != r.end(); ++b) {
            Job job = job0;
            job.block = b;
            Sums& sums = threadSums.local();
            const glm::dvec3 star = scene.stars[job.star].position;
            Rng rng(params.seed, job.star, job.block);
            std::uint64_t collisions = 0, steps = 0;
            for (std::uint64_t i = 0; i < k_photonsPerBlock; ++i) {
                const std::size_t hero = std::size_t(i % 3);
                Vec3 dir = isotropic(rng);
                double t0, t1;
                if (!level->box().clipRay(star, {dir.x, dir.y, dir.z}, t0, t1)) continue;
                const Vec3 entry{star.x + t0 * dir.x, star.y + t0 * dir.y, star.z + t0 * dir.z};
                // The first collision forced inside the dust (the direct light is not tallied):
                // the path's whole depth T, then a depth from the hero's exponential truncated to
                // it, each channel's weight times its probability 1 − e^{−k_c T} of colliding at
                // all (Cashwell & Everett 1959; Lux & Koblinger ch. 5), through HeroPath's F_c.
                Vec3 pos = entry;
                double through = 0.0;
                {
                    Vec3 p = entry;
                    track(t, p, dir, std::numeric_limits<double>::infinity(), steps, noDeposit, &through);
                }
                if (!(through > 0.0)) continue;
                HeroPath path;
                for (std::size_t c = 0; c < 3; ++c) {
                    path.k[c] = k[c];
                    path.logK[c] = std::log(k[c]);
                    path.F[c] = -std::expm1(-k[c] * through);
                    path.logF[c] = std::log(path.F[c]);
                }
                const double first = -std::log1p(-rng.uniform() * path.F[hero]) / k[hero];
                if (!track(t, pos, dir, first, steps, noDeposit)) continue;  // rounding at the far edge
                path.depth = first;
                // The voxel table holds every order of scattering inside the voxel of the first
                // collision (its Monte-Carlo follows each photon until it leaves the voxel's
                // sphere, DESIGN.md "Monte-Carlo voxel table"), so the tally starts where the path
                // first leaves that voxel (of the dust's level 0, whatever the tally grid):
                // tallied from the first collision, the in-voxel orders ≥ 2 were counted twice
                // (docs/rendering.md "Double counting").
                const Vec3 rel{(pos.x - fineOrigin.x) / fineVoxel.x, (pos.y - fineOrigin.y) / fineVoxel.y,
                               (pos.z - fineOrigin.z) / fineVoxel.z};
                const glm::dvec3 voxelLo =
                    fineOrigin + glm::dvec3(std::floor(rel.x), std::floor(rel.y), std::floor(rel.z)) * fineVoxel;
                const glm::dvec3 voxelHi = voxelLo + fineVoxel;
                bool inFirstVoxel = true;
                // The weight every channel shares: a per collision and the roulette's factor.
                double w = 1.0;
                for (;;) {
                    ++collisions;
                    ++path.collisions;
                    w *= a;  // each interaction keeps the fraction a (DESIGN.md)
                    if (w < optics::detail::k_rouletteThreshold) {
                        if (rng.uniform() * optics::detail::k_rouletteThreshold >= w) break;
                        w = optics::detail::k_rouletteThreshold;
                    }
                    dir = optics::detail::scatterDirection(dir, phase.sampleMu(rng.uniform()), rng);
                    // Each cell crossed is tallied per channel with ∫ W_c ds over its track, W_c
                    // changing with the depth along it. ln W_c's derivatives in D are bounded by
                    // k_max − k_min (its second is a variance of the k_j, ≤ (k_max − k_min)²/4), so
                    // over a depth h with (k_max − k_min) h ≤ k_midpointSpread the midpoint rule is
                    // within k_midpointSpread²/24 ≈ 1e-4 of the deposit; longer tracks take 2-point
                    // Gauss-Legendre per panel of at most 1/(k_max − k_min) of depth, over which
                    // ln W_c bends by at most 1/4: error below 1e-4 (Abramowitz & Stegun 25.4.30).
                    // The flight's track inside the first collision's voxel, [0, excluded).
                    double excluded = 0.0, travelled = 0.0;
                    if (inFirstVoxel) {
                        excluded = std::numeric_limits<double>::infinity();
                        const double p[3] = {pos.x, pos.y, pos.z}, dv[3] = {dir.x, dir.y, dir.z};
                        for (int ax = 0; ax < 3; ++ax)
                            if (dv[ax] != 0.0)
                                excluded = std::min(excluded, ((dv[ax] > 0.0 ? voxelHi[ax] : voxelLo[ax]) - p[ax]) / dv[ax]);
                        excluded = std::max(0.0, excluded);
                    }
                    auto deposit = [&](std::size_t cell, double length, double before, double dTau) {
                        if (travelled < excluded) {
                            // The part of this cell's track beyond the first voxel, with its
                            // depths (κ = dTau / length over the cell).
                            const double cut = std::min(length, excluded - travelled);
                            travelled += length;
                            if (!(length > cut)) return;
                            const double f = cut / length;
                            before += f * dTau;
                            dTau -= f * dTau;
                            length -= cut;
                        } else {
                            travelled += length;
                        }
                        std::array<double, 3> integral{};
                        double scale = w * length;
                        if (dTau * kSpread <= k_midpointSpread) {
                            integral = path.ratios(before + 0.5 * dTau);
                        } else {
                            const int panels = std::min(16, 1 + int(dTau * kSpread));
                            const double h = dTau / panels;
                            for (int panel = 0; panel < panels; ++panel)
                                for (double node : {k_gaussNode0, k_gaussNode1}) {
                                    const std::array<double, 3> ratio = path.ratios(before + (panel + node) * h);
                                    for (std::size_t c = 0; c < 3; ++c) integral[c] += ratio[c];
                                }
                            scale /= 2.0 * panels;
                        }
                        for (std::size_t c = 0; c < 3; ++c)
                            sums.add(c, cell, integral[c] * scale * unit / quantum, dir);
                    };
                    const double flight = -std::log(rng.uniformOpenZero()) / k[hero];
                    const Vec3 from = pos;
                    if (!track(t, pos, dir, flight, steps, deposit)) break;  // left the dust's box
                    path.depth += flight;
                    // Still inside the first voxel when the next collision is (a photon that
                    // left it and came back is tallied: the table's photons do not come back).
                    if (inFirstVoxel) {
                        const double moved = std::sqrt((pos.x - from.x) * (pos.x - from.x) + (pos.y - from.y) * (pos.y - from.y) +
                                                       (pos.z - from.z) * (pos.z - from.z));
                        inFirstVoxel = moved < excluded;
                    }
                }
            }
            photons += k_photonsPerBlock;
            interactions += collisions;
            cellSteps += steps;
        }
    });

    // The threads' integer sums: exact, so in any order.
    std::array<std::vector<std::int64_t>, 3> sums;
    for (auto& v : sums) v.assign(4 * level->values().size(), 0);
    for (const Sums& s : threadSums)
        for (std::size_t c = 0; c < 3; ++c)
            for (std::size_t i = 0; i < sums[c].size(); ++i) sums[c][i] += s.values[c][i];
    for (std::size_t c = 0; c < 3; ++c) {
        volumes::Grid<glm::vec4> g(n, level->box(), volumes::MemoryBudget::system(), "multiple scattering");
        const double scale = quantum / walk.cellVolume;  // φ = Σ w ℓ / V
        const std::vector<std::int64_t>& s = sums[c];
        for (int z = 0; z < n.nz; ++z)
            for (int y = 0; y < n.ny; ++y)
                for (int x = 0; x < n.nx; ++x) {
                    const std::size_t i = t.cell(x, y, z);
                    g.at(x, y, z) = glm::vec4(float(double(s[4 * i + 0]) * scale), float(double(s[4 * i + 1]) * scale),
                                              float(double(s[4 * i + 2]) * scale), float(double(s[4 * i + 3]) * scale));
                }
        out.maxSource[c] = maxSource(g, out.g);
        out.moments[c] = std::move(g);
    }
    stats.photons += photons;
    stats.interactions += interactions;
    stats.cellSteps += cellSteps;
    return out;
}

// Star s's light in channel c, Φ_c,s (never negative).
double starFlux(const RenderScene& scene, std::size_t s, std::size_t c) {
    const optics::Rgb& l = scene.stars[s].luminosity;
    return std::max(0.0, c == 0 ? l.r : (c == 1 ? l.g : l.b));
}

}  // namespace

int multipleScatteringTallyLevel(const volumes::GridDims& level0, int maxGridEdge) {
    int level = 0;
    for (volumes::GridDims d = level0;
         std::max({d.nx, d.ny, d.nz}) > maxGridEdge && level + 1 < volumes::maxPyramidLevels(level0); ++level)
        d = {(d.nx + 1) / 2, (d.ny + 1) / 2, (d.nz + 1) / 2};
    return level;
}

volumes::GridDims multipleScatteringTallyDims(const volumes::GridDims& level0, int maxGridEdge) {
    volumes::GridDims d = level0;
    for (int i = multipleScatteringTallyLevel(level0, maxGridEdge); i > 0; --i)
        d = {(d.nx + 1) / 2, (d.ny + 1) / 2, (d.nz + 1) / 2};
    return d;
}

std::vector<std::uint64_t> multipleScatteringBlocks(const RenderScene& scene, const MultipleScatteringParams& params) {
    params.validate();
    // Photons per star in proportion to the star's share of the luminosity summed over the
    // channels, but at least a quarter of an equal share (a faint star's light still converges),
    // the share rounded to the nearest power of two (in its logarithm), then up to whole blocks:
    // while the luminosities animate, a star's photons, and so its solution, stay the same until
    // its share moves past a factor √2 (one star: always all the photons).
    auto starTotal = [&](std::size_t s) { return starFlux(scene, s, 0) + starFlux(scene, s, 1) + starFlux(scene, s, 2); };
    double total = 0.0;
    for (std::size_t s = 0; s < scene.stars.size(); ++s) total += starTotal(s);
    std::vector<std::uint64_t> blocks(scene.stars.size(), 0);
    for (std::size_t s = 0; s < scene.stars.size() && total > 0.0; ++s) {
        if (!(starTotal(s) > 0.0)) continue;
        const double share = 0.25 / double(scene.stars.size()) + 0.75 * starTotal(s) / total;
        const double rounded = std::exp2(std::round(std::log2(share)));
        blocks[s] = std::max<std::uint64_t>(
            1, std::uint64_t(std::ceil(rounded * double(params.photons) / double(k_photonsPerBlock))));
    }
    return blocks;
}

MultipleScattering computeStarMultipleScattering(const RenderScene& scene, std::size_t star, std::uint64_t blocks,
                                                 const optics::PhaseFunction& phase,
                                                 const MultipleScatteringParams& params,
                                                 MultipleScatteringStats* stats) {
    DD_CHECK(star < scene.stars.size() && blocks > 0);
    const auto start = std::chrono::steady_clock::now();
    const std::unique_ptr<Walk> walk = makeWalk(scene, params);
    MultipleScatteringStats s;
    MultipleScattering out = traceStar(*walk, scene, star, blocks, phase, params, s);
    s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (stats) *stats = s;
    return out;
}

MultipleScattering combineMultipleScattering(const RenderScene& scene,
                                             const std::vector<const MultipleScattering*>& perStar) {
    DD_CHECK(perStar.size() == scene.stars.size());
    MultipleScattering out;
    const MultipleScattering* first = nullptr;
    for (const MultipleScattering* m : perStar)
        if (m && !first) first = m;
    DD_CHECK(first != nullptr);
    out.g = first->g;
    for (std::size_t c = 0; c < 3; ++c) {
        const volumes::Grid<glm::vec4>& shape = first->moments[c];
        volumes::Grid<glm::vec4> g(shape.dims(), shape.box(), volumes::MemoryBudget::system(), "multiple scattering");
        std::vector<glm::dvec4> sum(shape.values().size(), glm::dvec4(0.0));
        for (std::size_t s = 0; s < perStar.size(); ++s) {
            if (!perStar[s]) continue;
            const volumes::Grid<glm::vec4>& m = perStar[s]->moments[c];
            DD_CHECK(m.dims() == shape.dims());
            const double phi = starFlux(scene, s, c);
            for (std::size_t i = 0; i < sum.size(); ++i) sum[i] += phi * glm::dvec4(m.values()[i]);
        }
        for (std::size_t i = 0; i < sum.size(); ++i) g.values()[i] = glm::vec4(sum[i]);
        out.maxSource[c] = maxSource(g, out.g);
        out.moments[c] = std::move(g);
    }
    return out;
}

MultipleScattering computeMultipleScattering(const RenderScene& scene, const optics::PhaseFunction& phase,
                                             const MultipleScatteringParams& params,
                                             MultipleScatteringStats* stats) {
    const auto start = std::chrono::steady_clock::now();
    const std::unique_ptr<Walk> walk = makeWalk(scene, params);
    const std::vector<std::uint64_t> blocks = multipleScatteringBlocks(scene, params);
    MultipleScatteringStats s;
    std::vector<MultipleScattering> solutions;
    solutions.reserve(scene.stars.size());
    std::vector<const MultipleScattering*> perStar(scene.stars.size(), nullptr);
    for (std::size_t star = 0; star < scene.stars.size(); ++star)
        if (blocks[star] > 0) perStar[star] = &solutions.emplace_back(traceStar(*walk, scene, star, blocks[star], phase, params, s));
    MultipleScattering out;
    if (!solutions.empty()) {
        out = combineMultipleScattering(scene, perStar);
    } else {
        // No light: every moment zero, on the tally grid.
        out.g = phase.meanCosine();
        for (auto& g : out.moments)
            g = volumes::Grid<glm::vec4>(walk->t.n, walk->level->box(), volumes::MemoryBudget::system(),
                                         "multiple scattering");
    }
    s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (stats) *stats = s;
    return out;
}

}  // namespace dustdome::render
