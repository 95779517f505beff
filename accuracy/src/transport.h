#pragma once
// The transport kernels shared by the reference's two drivers (the slab photons of slab.cpp and
// the camera paths of path_tracer.cpp), so that the slab benchmarks validate the code that renders
// images: a random-number stream, direction sampling from a phase function, delta (Woodcock)
// tracking to the next real collision, and ratio tracking for transmittance. Independent of
// core/optics' voxel-table walk (optics/photon_walk.h), which is what this reference checks.
//
// A Medium provides, for one channel:
//   bool clip(o, d, t0, t1) const  -- the ray's parameter interval inside the medium's support
//   double majorant() const        -- σ̄ ≥ σ_ext(x) everywhere in the support (> 0)
//   double sigmaExt(x) const       -- the extinction coefficient σ_ext = σ_sct / a (1/length)
#include "dustdome/base/random.h"

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>

namespace dustdome::accuracy::detail {

// xoshiro256+ (core/base random.h); each pixel or photon block gets its own stream from
// (seed, stream id), so results never depend on which thread ran what.
class Rng : public Xoshiro256Plus {
public:
    Rng(std::uint64_t seed, std::uint64_t stream) : Xoshiro256Plus(seed ^ (stream * 0xD1B54A32D192ED03ull)) {}
    // An exponential free path of unit rate: −ln(1 − ξ), finite since 1 − ξ ≥ 2^-53.
    double exponential() { return -std::log(1.0 - uniform()); }
};

// A unit vector at cosine mu from d with a uniform azimuth (the scattering geometry of paper 000's
// appendix): an orthonormal frame around d (Duff et al. 2017, "Building an orthonormal basis,
// revisited", listing 3), then (sinθ cosφ, sinθ sinφ, cosθ).
inline glm::dvec3 rotateDirection(const glm::dvec3& d, double mu, double xiPhi) {
    const double sign = std::copysign(1.0, d.z);
    const double a = -1.0 / (sign + d.z);
    const double b = d.x * d.y * a;
    const glm::dvec3 t1{1.0 + sign * d.x * d.x * a, sign * b, -sign * d.x};
    const glm::dvec3 t2{b, sign + d.y * d.y * a, -d.y};
    const double sinTheta = std::sqrt(std::max(0.0, 1.0 - mu * mu));
    const double phi = 2.0 * std::numbers::pi * xiPhi;
    return glm::normalize(sinTheta * std::cos(phi) * t1 + sinTheta * std::sin(phi) * t2 + mu * d);
}

// Delta tracking (Woodcock et al. 1965; Novák et al. 2018, "Monte Carlo methods for volumetric
// light transport simulation", eq. 20-21): tentative collisions at rate σ̄ along [t0, t1); each is
// real with probability σ_ext(x)/σ̄. Returns the distance of the first real collision, or +∞ when
// the ray leaves. onTentative(x) is called at every tentative collision (the emission estimator
// j/σ̄ of the null-collision formulation, Novák et al. eq. 16) before the real/null choice.
template <typename Medium, typename OnTentative>
double deltaTrack(const Medium& m, const glm::dvec3& o, const glm::dvec3& d, double t0, double t1,
                  Rng& rng, OnTentative&& onTentative) {
    const double invMajorant = 1.0 / m.majorant();
    double t = t0;
    for (;;) {
        t += rng.exponential() * invMajorant;
        if (!(t < t1)) return std::numeric_limits<double>::infinity();
        const glm::dvec3 x = o + t * d;
        onTentative(x);
        if (rng.uniform() * m.majorant() < m.sigmaExt(x)) return t;
    }
}

// Ratio tracking (Cramer 1978; Novák et al. 2014, "Residual ratio tracking", eq. 6): an unbiased
// estimate of exp(−∫ σ_ext) over [t0, t1), the product of (1 − σ_ext/σ̄) at tentative collisions.
// Once the estimate falls below 1e-3 Russian roulette halves the work without bias (survivors are
// doubled).
template <typename Medium>
double ratioTrack(const Medium& m, const glm::dvec3& o, const glm::dvec3& d, double t0, double t1,
                  Rng& rng) {
    const double invMajorant = 1.0 / m.majorant();
    double T = 1.0, t = t0;
    for (;;) {
        t += rng.exponential() * invMajorant;
        if (!(t < t1)) return T;
        T *= 1.0 - m.sigmaExt(o + t * d) * invMajorant;
        if (T < 1e-3) {
            if (rng.uniform() < 0.5) return 0.0;
            T *= 2.0;
        }
    }
}

// Russian roulette on a path's weight (unbiased: survivors carry weight/q). Below this weight a
// path survives with probability weight/k_rouletteWeight.
inline constexpr double k_rouletteWeight = 0.1;
inline bool roulette(double& weight, Rng& rng) {
    if (weight >= k_rouletteWeight) return true;
    if (rng.uniform() * k_rouletteWeight >= weight) return false;
    weight = k_rouletteWeight;
    return true;
}

}  // namespace dustdome::accuracy::detail
