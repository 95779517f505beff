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

// Photons per random stream (a block is one unit of parallel work).
constexpr std::uint64_t k_photonsPerBlock = 4096;

// The tally grid of one channel: its extinction per cell, and per cell the fixed-point sums of
// w ℓ ω (x, y, z) and w ℓ. Integer sums are exact and associative, so each thread adds into its
// own copy and the copies' total does not depend on which thread traced which block (an atomic
// add per cell crossed cost half the walk on 2 cores).
struct Tally {
    volumes::GridDims n;
    glm::dvec3 origin{0.0}, voxel{1.0};
    std::vector<double> kappa;  // k_c σ / a per pc
    double quantum = 1.0;       // weight × pc per integer unit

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

// One thread's sums for the three channels: 4 per cell per channel.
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
// through the piecewise-constant extinction, cell by cell (Amanatides & Woo 1987, "A fast voxel
// traversal algorithm for ray tracing"), until it has crossed the optical depth tau (a collision:
// pos moves there, true) or leaves the box (false). With sums each cell crossed is tallied
// with the weight w times its track length; `crossed`, if given, receives the depth crossed (with tau = ∞:
// the path's whole depth to the box's edge).
bool track(const Tally& t, Vec3& pos, const Vec3& d, double tau, double w, std::uint64_t& steps,
           Sums* sums = nullptr, std::size_t channel = 0, double* crossed = nullptr) {
    const double q = w / t.quantum;  // the weight in integer units per pc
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
            if (sums) sums->add(channel, c, q * s, d);
            tNow += s;
            pos = {pos.x + tNow * d.x, pos.y + tNow * d.y, pos.z + tNow * d.z};
            if (crossed) *crossed = depth + tau;
            return true;
        }
        if (sums && seg > 0.0) sums->add(channel, c, q * seg, d);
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

struct Job {
    std::size_t channel, star;
    std::uint64_t block;
    double weight;  // the starting weight of each photon: Φ_c / N_s
};

}  // namespace

MultipleScattering computeMultipleScattering(const RenderScene& scene, const optics::PhaseFunction& phase,
                                             const MultipleScatteringParams& params,
                                             MultipleScatteringStats* stats) {
    params.validate();
    DD_CHECK(scene.dust != nullptr);
    const auto start = std::chrono::steady_clock::now();
    // The tally grid: the first pyramid level with every edge ≤ maxGridEdge, from the scene's
    // pyramid or, when it has too few levels, a pyramid built here from its level 0.
    auto fits = [&](const volumes::GridDims& d) {
        return std::max({d.nx, d.ny, d.nz}) <= params.maxGridEdge;
    };
    const volumes::DustGrid* level = nullptr;
    std::unique_ptr<volumes::DustPyramid> own;
    for (int i = 0; i < scene.dust->levelCount() && !level; ++i)
        if (fits(scene.dust->level(i).dims())) level = &scene.dust->level(i);
    if (!level) {
        const volumes::DustGrid& top = scene.dust->level(0);
        int count = 1;
        for (volumes::GridDims d = top.dims(); !fits(d) && count < volumes::maxPyramidLevels(top.dims()); ++count)
            d = {(d.nx + 1) / 2, (d.ny + 1) / 2, (d.nz + 1) / 2};
        own = std::make_unique<volumes::DustPyramid>(top, count, volumes::MemoryBudget::system());
        level = &own->level(own->levelCount() - 1);
    }
    const RenderOptics& o = scene.optics;
    const double a = std::max(o.albedo, march::k_minAlbedo);
    const double k[3] = {o.extinctionRatio.r, o.extinctionRatio.g, o.extinctionRatio.b};

    MultipleScattering out;
    out.g = phase.meanCosine();
    std::array<Tally, 3> tallies;
    const volumes::GridDims& n = level->dims();
    const double cellVolume = level->voxelSize().x * level->voxelSize().y * level->voxelSize().z;
    const double minEdge = std::min({level->voxelSize().x, level->voxelSize().y, level->voxelSize().z});

    // Photons per star and channel, in proportion to the star's share of the channel's
    // luminosity but at least a quarter of an equal share (a faint star's light still converges),
    // rounded up to whole blocks; each photon then starts with Φ_c,s / N_s.
    std::vector<Job> jobs;
    for (std::size_t c = 0; c < 3; ++c) {
        Tally& t = tallies[c];
        t.n = n;
        t.origin = level->box().origin;
        t.voxel = level->voxelSize();
        t.kappa.resize(level->values().size());
        for (std::size_t i = 0; i < t.kappa.size(); ++i) {
            const double v = double(level->values()[i]);
            t.kappa[i] = std::isfinite(v) && v > 0.0 ? k[c] * o.densityScale * v / a : 0.0;  // τ_opt = τ_sct / a
        }
        double total = 0.0;
        auto phi = [&](std::size_t s) {
            const optics::Rgb& l = scene.stars[s].luminosity;
            return std::max(0.0, c == 0 ? l.r : (c == 1 ? l.g : l.b));
        };
        for (std::size_t s = 0; s < scene.stars.size(); ++s) total += phi(s);
        double maxWeight = 0.0;
        for (std::size_t s = 0; s < scene.stars.size() && total > 0.0; ++s) {
            if (!(phi(s) > 0.0)) continue;
            const double share = 0.25 / double(scene.stars.size()) + 0.75 * phi(s) / total;
            const std::uint64_t blocks =
                std::max<std::uint64_t>(1, std::uint64_t(std::ceil(share * double(params.photons) / double(k_photonsPerBlock))));
            const double weight = phi(s) / double(blocks * k_photonsPerBlock);
            maxWeight = std::max(maxWeight, weight);
            for (std::uint64_t b = 0; b < blocks; ++b) jobs.push_back({c, s, b, weight});
        }
        // A deposit of the largest starting weight over the smallest cell edge is 2^32 units:
        // rounding costs 2^-33 of it, and ~10^9 such deposits fit in one cell's int64.
        t.quantum = maxWeight > 0.0 ? maxWeight * minEdge * 0x1.0p-32 : 1.0;
    }

    std::atomic<std::uint64_t> photons{0}, interactions{0}, cellSteps{0};
    tbb::enumerable_thread_specific<Sums> threadSums([&] {
        Sums s;
        for (auto& v : s.values) v.assign(4 * level->values().size(), 0);
        return s;
    });
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, jobs.size(), 1), [&](const tbb::blocked_range<std::size_t>& r) {
        for (std::size_t j = r.begin(); j != r.end(); ++j) {
            const Job& job = jobs[j];
            const Tally& t = tallies[job.channel];
            Sums& sums = threadSums.local();
            const glm::dvec3 star = scene.stars[job.star].position;
            Rng rng(params.seed, job.channel * 0x10000 + job.star, job.block);
            std::uint64_t collisions = 0, steps = 0;
            for (std::uint64_t i = 0; i < k_photonsPerBlock; ++i) {
                Vec3 dir = isotropic(rng);
                double t0, t1;
                if (!level->box().clipRay(star, {dir.x, dir.y, dir.z}, t0, t1)) continue;
                const Vec3 entry{star.x + t0 * dir.x, star.y + t0 * dir.y, star.z + t0 * dir.z};
                // The first collision forced inside the dust (the direct light is not tallied):
                // the path's whole depth τ, then a depth from the exponential truncated to it,
                // the weight times the probability 1 − e^{−τ} of colliding at all (Cashwell &
                // Everett 1959; Lux & Koblinger ch. 5).
                Vec3 pos = entry;
                double through = 0.0;
                {
                    Vec3 p = entry;
                    track(t, p, dir, std::numeric_limits<double>::infinity(), 0.0, steps, nullptr, 0, &through);
                }
                if (!(through > 0.0)) continue;
                const double collide = -std::expm1(-through);
                if (!track(t, pos, dir, -std::log1p(-rng.uniform() * collide), 0.0, steps)) continue;  // rounding at the far edge
                double w = job.weight * collide;
                const double rouletteWeight = optics::detail::k_rouletteThreshold * w;
                for (;;) {
                    ++collisions;
                    w *= a;  // each interaction keeps the fraction a (DESIGN.md)
                    if (w < rouletteWeight) {
                        if (rng.uniform() * rouletteWeight >= w) break;
                        w = rouletteWeight;
                    }
                    dir = optics::detail::scatterDirection(dir, phase.sampleMu(rng.uniform()), rng);
                    if (!track(t, pos, dir, -std::log(rng.uniformOpenZero()), w, steps, &sums, job.channel)) break;  // left the dust's box
                }
            }
            photons += k_photonsPerBlock;
            interactions += collisions;
            cellSteps += steps;
        }
    });

    // The threads' integer sums: exact, so in any order.
    std::array<std::vector<std::int64_t>, 3> total;
    for (auto& v : total) v.assign(4 * level->values().size(), 0);
    for (const Sums& s : threadSums)
        for (std::size_t c = 0; c < 3; ++c)
            for (std::size_t i = 0; i < total[c].size(); ++i) total[c][i] += s.values[c][i];
    for (std::size_t c = 0; c < 3; ++c) {
        const Tally& t = tallies[c];
        const std::vector<std::int64_t>& sums = total[c];
        volumes::Grid<glm::vec4> g(n, level->box(), volumes::MemoryBudget::system(), "multiple scattering");
        const double scale = t.quantum / cellVolume;  // φ = Σ w ℓ / V
        for (int z = 0; z < n.nz; ++z)
            for (int y = 0; y < n.ny; ++y)
                for (int x = 0; x < n.nx; ++x) {
                    const std::size_t i = t.cell(x, y, z);
                    g.at(x, y, z) = glm::vec4(float(double(sums[4 * i + 0]) * scale), float(double(sums[4 * i + 1]) * scale),
                                              float(double(sums[4 * i + 2]) * scale), float(double(sums[4 * i + 3]) * scale));
                }
        out.moments[c] = std::move(g);
    }
    if (stats) {
        stats->photons = photons;
        stats->interactions = interactions;
        stats->cellSteps = cellSteps;
        stats->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    }
    return out;
}

}  // namespace dustdome::render
