#pragma once
// The plane-parallel slab problems of shared/DESIGN.md "Reference values for tests" (van de Hulst
// 1980; the DISORT test problems, Stamnes et al. 1988), solved with the reference path tracer's own
// transport kernels (src/transport.h: delta tracking, phase sampling, Russian roulette), so that
// these benchmarks validate the code that renders the reference images.
#include "dustdome/optics/phase_function.h"

#include <cstdint>

namespace dustdome::accuracy {

struct SlabProblem {
    double opticalDepth = 1.0;  // τ, extinction optical depth of the slab (normal to it)
    double albedo = 1.0;        // single-scattering albedo a
    const optics::PhaseFunction* phase = nullptr;
    double mu0 = 1.0;  // cosine of the incidence angle (1: normal)
    // Delta tracking runs against a majorant of this many times the (uniform) extinction, so that
    // null collisions, which every heterogeneous scene relies on, are exercised too.
    double majorantFactor = 1.5;
    void validate() const;  // throws dustdome::Error naming the field
};

// Fractions of the unit incident flux, each with its Monte-Carlo standard error.
struct SlabResult {
    double reflected = 0, reflectedError = 0;
    double transmittedDiffuse = 0, transmittedDiffuseError = 0;  // scattered at least once
    double transmittedDirect = 0;  // unscattered (its expectation is exp(−τ/μ0))
    double absorbed = 0;           // 1 − the rest (the weight lost to albedo and roulette)
    std::uint64_t photons = 0;
    double seconds = 0.0;
};

// photons: rounded up to whole blocks of k_slabPhotonsPerBlock; deterministic for (problem,
// photons, seed) whatever the thread count.
inline constexpr std::uint64_t k_slabPhotonsPerBlock = 4096;
SlabResult simulateSlab(const SlabProblem& problem, std::uint64_t photons, std::uint64_t seed = 1);

}  // namespace dustdome::accuracy
