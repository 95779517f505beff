#pragma once
// The uniform dust sphere lit by a star at its centre (issue 21): the fraction of the star's light
// that escapes after scattering at least once, exactly (a Monte-Carlo of the sphere itself, with
// the reference path tracer's transport kernels, src/transport.h) and as the fast renderer
// draws it (the whole sphere seen from outside: by spherical symmetry the flux F at distance D
// gives the escaping fraction 4π D² F / L). Published all-orders values (DIRTY, Gordon et al.
// 2001, ApJ 551, 269, their uniform sphere with a central star, a = g = 0.6): 0.0555 at radial
// τ = 0.1, 0.2825 at τ = 1, 0.0747 at τ = 5; at a = 1 every photon that interacts escapes,
// 1 − e^{−τ}.
#include "dustdome/optics/phase_function.h"

#include <array>
#include <cstdint>

namespace dustdome::accuracy {

struct SphereProblem {
    double opticalDepth = 1.0;  // τ, the radial extinction optical depth
    double albedo = 0.6;
    const optics::PhaseFunction* phase = nullptr;
    void validate() const;  // throws dustdome::Error naming the field
};

struct SphereResult {
    double escapedScattered = 0, escapedScatteredError = 0;  // scattered at least once
    double escapedOnce = 0, escapedOnceError = 0;  // scattered exactly once (single scattering)
    double escapedDirect = 0;  // unscattered (its expectation is e^{−τ})
    double absorbed = 0;       // 1 − the rest
    std::uint64_t photons = 0;
};

// photons: rounded up to whole blocks of 4096; deterministic for (problem, photons, seed).
SphereResult simulateSphere(const SphereProblem& problem, std::uint64_t photons, std::uint64_t seed = 1);

}  // namespace dustdome::accuracy
