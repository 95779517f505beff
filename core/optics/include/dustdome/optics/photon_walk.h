#pragma once
// The photon random walk shared by the voxel table (scattering_table.cpp), the slab used to
// validate it against published results (tests) and the renderer's object-space multiple
// scattering (render/multiple_scattering.cpp): its random streams and its scattering rotation.
#include "dustdome/base/random.h"

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace dustdome::optics::detail {

// xoshiro256+ (core/base random.h), seeded per photon block from (seed, row, block).
class Rng : public Xoshiro256Plus {
public:
    explicit Rng(std::uint64_t seed) : Xoshiro256Plus(seed) {}
    Rng(std::uint64_t seed, std::uint64_t stream1, std::uint64_t stream2)
        : Xoshiro256Plus(streamState(seed, stream1, stream2)) {}

private:
    static std::uint64_t streamState(std::uint64_t seed, std::uint64_t stream1, std::uint64_t stream2) {
        std::uint64_t sm = seed;
        std::uint64_t mixed = splitMix64(sm) ^ stream1;
        mixed = splitMix64(mixed) ^ stream2;
        return splitMix64(mixed);
    }
};

struct Vec3 {
    double x, y, z;
};

// New direction after scattering by cos θ = mu with a uniform azimuth φ (paper 000 appendix,
// after Witt 1977 / MCML):
//   d'_x = sinθ/z (d_x d_z cosφ − d_y sinφ) + d_x cosθ
//   d'_y = sinθ/z (d_y d_z cosφ + d_x sinφ) + d_y cosθ
//   d'_z = −z sinθ cosφ + d_z cosθ,            z = sqrt(1 − d_z²).
// The azimuth comes from a uniform point (u, v) in the unit disk, cosφ = (u² − v²)/r² and
// sinφ = 2uv/r² (exact, and cheaper than sin/cos). Writing k = sinθ/(z r²), so that
// z sinθ/r² = (1 − d_z²) k, leaves one division and one square root per scattering:
// k = sqrt((1 − μ²) / ((1 − d_z²) r⁴)).
inline Vec3 scatterDirection(const Vec3& d, double mu, Rng& rng) {
    double u, v, r2;
    do {
        u = 2.0 * rng.uniform() - 1.0;
        v = 2.0 * rng.uniform() - 1.0;
        r2 = u * u + v * v;
    } while (r2 > 1.0 || r2 == 0.0);
    const double c = u * u - v * v;  // r² cosφ
    const double s = 2.0 * u * v;    // r² sinφ
    const double sin2Theta = std::max(0.0, 1.0 - mu * mu);
    // z² = d_x² + d_y² rather than 1 − d_z²: the same for a unit vector, but accurate when d is
    // within a hair of ±z. The appendix switches to the axis-aligned formula below at
    // |d_z| > 0.9999, which ignores d_x, d_y and tilts the new direction by up to ~1e-2 rad; here
    // the axis-aligned form is only used where d is ±z to within 1e-12.
    const double z2 = d.x * d.x + d.y * d.y;
    if (z2 < 1e-24) {
        const double k = std::sqrt(sin2Theta) / r2;
        return {k * c, k * s, d.z > 0.0 ? mu : -mu};
    }
    const double k = std::sqrt(sin2Theta / (z2 * r2 * r2));
    // The rotation preserves the norm up to rounding; the drift grows like sqrt(steps)·1e-16,
    // below 1e-12 even for the ~10^6-step walks of a = 1 at τ = 10^3, so no renormalization.
    return {k * (d.x * d.z * c - d.y * s) + d.x * mu, k * (d.y * d.z * c + d.x * s) + d.y * mu,
            -z2 * k * c + d.z * mu};
}

// Weight below which Russian roulette plays, relative to the photon's starting weight; a photon
// that survives the roulette (probability w / threshold) continues with the threshold weight,
// which keeps the estimate unbiased (e.g. Dupree & Fraley, "A Monte Carlo Primer", ch. 7).
inline constexpr double k_rouletteThreshold = 0.1;

// Walks one photon from a first interaction at pos (direction dir, weight w, already arrived at
// the interaction site) until it leaves geom or dies in the roulette. sigmaExt = σ_sct/a;
// each interaction multiplies the weight by the albedo (shared/DESIGN.md). geom.outside(pos)
// says whether a point is outside; since a free path from inside a convex body crosses its
// surface at most once, the photon left along the path exactly when the path's end is outside,
// so no distance to the surface (and no square root) is needed. geom.exit(dir, w) tallies.
// Returns the number of interactions.
template <class Phase, class Geometry>
std::uint64_t walkPhoton(Vec3 pos, Vec3 dir, double w, double albedo, double sigmaExt,
                         const Phase& phase, const Geometry& geom, Rng& rng) {
    const double rouletteWeight = k_rouletteThreshold * w;
    const double invSigma = 1.0 / sigmaExt;
    std::uint64_t interactions = 0;
    for (;;) {
        ++interactions;
        w *= albedo;
        if (w < rouletteWeight) {
            if (rng.uniform() * rouletteWeight >= w) return interactions;
            w = rouletteWeight;
        }
        dir = scatterDirection(dir, phase.sample(rng.uniform()), rng);
        // Free path with σ_ext (paper 000 appendix: r = −ln(1 − u)/σ, 1 − u uniform in (0, 1]).
        const double s = -std::log(rng.uniformOpenZero()) * invSigma;
        pos = {pos.x + s * dir.x, pos.y + s * dir.y, pos.z + s * dir.z};
        if (geom.outside(pos)) {
            geom.exit(dir, w);
            return interactions;
        }
    }
}

}  // namespace dustdome::optics::detail
