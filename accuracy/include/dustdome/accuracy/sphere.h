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
#include "dustdome/optics/scattering_table.h"
#include "dustdome/scene/scene.h"
#include "dustdome/volumes/pyramid.h"

#include <array>
#include <cstdint>
#include <memory>

namespace dustdome::render {
class GpuRenderer;
}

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

// The box [−1, 1]³ of n³ voxels with the uniform sphere of `radius` (V-band σ_sct per pc `sigma`
// inside), each voxel holding the sphere's share of its volume (4³ sub-samples) so that its mass
// and radial depth do not jump with the grid, as a pyramid of 4 levels. half: only the half
// x ≥ 0 (a sharp plane through the centre).
std::unique_ptr<volumes::DustPyramid> uniformSpherePyramid(int n, double radius, double sigma, bool half = false);

// The scattering table of the sphere's voxels (τ_sct below 0.3 at 32³ and more: rows to τ = 1).
optics::ScatteringTableParams sphereTableParams(double albedo, double g, std::uint64_t photons, std::uint64_t seed);

// How the fast renderer treats light scattered more than once (scene::MultipleScattering).
struct SphereRenderCase {
    double opticalDepth = 1.0;  // radial, extinction, V band
    double albedo = 0.6, g = 0.6;
    double radius = 0.9;  // pc, in the box [−1, 1]³
    int grid = 64;        // voxels per edge
    int image = 256;      // pixels per edge of the view that frames the box
    scene::QualityPreset preset = scene::QualityPreset::Final;
    scene::MultipleScattering method = scene::MultipleScattering::Object;
    // Overrides of the preset's multiple-scattering parameters (render::multipleScatteringParams)
    // for measurement; 0: the preset's.
    std::uint64_t photons = 0;
    int maxGridEdge = 0;
    bool singleOnly = false;  // neither method: the single-scattered light alone
};

struct SphereRenderResult {
    std::array<double, 3> escaped{};  // per channel R, V, B (channel c sees the depth k_c τ)
    double renderSeconds = 0.0;
    double multipleSeconds = 0.0;  // the object-space solution (0 for the hierarchy)
    int multiresLevels = 0;        // what the automatic rule chose (the hierarchy)
};

// Renders the sphere from 40 pc with the preset's settings (frameMarchSettings) and the table
// given (it must be for case.albedo and case.g), on the GPU when gpu is given, else on the CPU,
// and integrates the image.
SphereRenderResult renderSphereEscape(const SphereRenderCase& c, const optics::ScatteringTable& table,
                                      render::GpuRenderer* gpu = nullptr);

// The object-space multiple scattering's cost (render::computeMultipleScattering) for a preset on
// the τ = 1 sphere at grid³ voxels with `stars` stars: the median of `runs` solutions.
struct MultipleScatteringTiming {
    double medianSeconds = 0.0;
    int gridEdge = 0;  // the tally grid's edge
    std::uint64_t photons = 0, cellSteps = 0;
};
MultipleScatteringTiming timeMultipleScattering(int grid, int stars, scene::QualityPreset preset, int runs);

}  // namespace dustdome::accuracy
