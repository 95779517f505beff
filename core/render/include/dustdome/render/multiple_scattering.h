#pragma once
// Multiple scattering in object space (issue 21 items 1, 2; docs/rendering.md "Multiple
// scattering"): the radiance of the light that has scattered at least once, reduced to its two
// lowest angular moments per channel on a coarse grid, computed by forward Monte-Carlo photons
// from the stars through the dust. The march adds the source it implies,
//     j_c(x, ω) = σ_sct,c(x) (φ0 + 3g φ1·ω) / (4π)
// (the Henyey-Greenstein phase function's Legendre expansion p = Σ (2l+1) g^l P_l / 4π,
// Henyey & Greenstein 1941, truncated at l = 1; e.g. Pharr, Jakob & Humphreys, "Physically Based
// Rendering", 4th ed., section 11.3, and Jensen, "Realistic Image Synthesis Using Photon Mapping",
// ch. 10), to the single-scattered source of the voxel table: the two together are every order of
// scattering. It depends on the dust, the stars and the optics, never on the camera: the frame
// pipeline computes it once per change (ScenePreparer) and both ray-casters read the same grid.
#include "dustdome/base/generation.h"
#include "dustdome/optics/phase_function.h"
#include "dustdome/volumes/grid.h"

#include <glm/vec4.hpp>

#include <array>
#include <cstdint>
#include <vector>

namespace dustdome::render {

struct RenderScene;

struct MultipleScatteringParams {
    // Photons, each carrying the three channels along one path (multiple_scattering.cpp's
    // HeroPath), shared among the stars (multipleScatteringBlocks: in proportion to their
    // luminosity summed over the channels, at least a quarter of an equal share each, the share
    // rounded to a power of two).
    std::uint64_t photons = 400000;
    // The tally grid: the first pyramid level of the dust whose every edge is at most this many
    // voxels (the dust averaged as the pyramid averages it; paper 000 section 4.2's levels).
    int maxGridEdge = 64;
    std::uint64_t seed = 1;
    // Throws dustdome::Error naming the bad field.
    void validate() const;
};

struct MultipleScatteringStats {
    std::uint64_t photons = 0;       // traced (each carries the three channels)
    std::uint64_t interactions = 0;  // collisions
    std::uint64_t cellSteps = 0;     // grid cells crossed
    double seconds = 0.0;
};

// The moments of the scattered light's radiance L_s per channel R, V, B (RenderScene's order),
// for the scene's star luminosities: a = φ0 = ∫ L_s dΩ (the fluence rate), rgb = φ1 = ∫ L_s ω dΩ
// (the flux vector), in the units of the stars' flux Φ/(4π r²) (luminosity per pc²), as cell
// means sampled trilinearly at the cell centres (volumes::Grid).
struct MultipleScattering {
    std::array<volumes::Grid<glm::vec4>, 3> moments;
    double g = 0.0;  // the phase function's mean cosine, for the l = 1 term
    // Per channel, a bound of march_shared.glsl's multipleScatteringSource over the grid's
    // trilinear interpolant and every direction: the largest φ0 times the lobe's peak
    // (1 + G)/(4π (1 − G)²) at the largest |φ1|/φ0 (interpolation cannot raise that ratio:
    // |Σ w_i φ1_i| ≤ Σ w_i |φ1_i|). The lit volume's scale (lit_volume.h).
    std::array<double, 3> maxSource{};
    // Changes with every new solution (base/generation.h): the GPU's upload key.
    Generation generation;
};

// Forward photons from each star (isotropic, first collision forced inside the dust), free paths
// through the tally grid's piecewise-constant extinction k_h σ / a of one channel h per photon (σ
// scaled by the scene's density scale), every channel weighted by the balance heuristic over the
// three channels' densities (hero-wavelength sampling: the channels share the paths, so their
// noise is correlated and the light's colour is far less noisy than its brightness),
// weight times a at each collision, Russian roulette below a tenth of the
// starting weight (optics/photon_walk.h), the phase function sampled by its inverse CDF; every
// path, from where it first leaves the level-0 voxel of its first collision (the voxel table
// holds every order inside that voxel), is tallied by its track length in each cell crossed
// (Lux & Koblinger, "Monte Carlo Particle Transport Methods", 1991, ch. 6: φ = Σ w ℓ / V).
// Deterministic: photon blocks have their own random streams from (seed, star, block)
// and the tallies are fixed-point integer sums, the same whatever the thread count or order.
// The tally grid of a dust grid of level-0 size `level0`: the first pyramid level (0-based; each
// level halves the edges, rounding up) whose every edge is at most maxGridEdge, or the last level
// a pyramid of that grid can have. computeMultipleScattering tallies on it, and the render's
// memory estimate counts it (sequence/frames.cpp).
int multipleScatteringTallyLevel(const volumes::GridDims& level0, int maxGridEdge);
volumes::GridDims multipleScatteringTallyDims(const volumes::GridDims& level0, int maxGridEdge);

// Every star of the scene: each star's solution (computeStarMultipleScattering, with the photons
// of multipleScatteringBlocks) combined by combineMultipleScattering.
MultipleScattering computeMultipleScattering(const RenderScene& scene, const optics::PhaseFunction& phase,
                                             const MultipleScatteringParams& params,
                                             MultipleScatteringStats* stats = nullptr);

// The solution is linear in each star's light: a photon's path does not depend on it (its hero
// channel is its index, its starting weight Φ_c / N in every channel), so the scene's moments are
// Σ_s Φ_c,s times star s's solution for Φ = 1, and an animation of a star's luminosity or colour
// costs a weighted sum of the stars' grids instead of a solve (ScenePreparer keeps one solution
// per star; docs/performance.md "Multiple scattering").
//
// The photon blocks (4095 photons each, multiple_scattering.cpp) of each star of the scene: in proportion to
// its share of the luminosity (summed over the channels), at least a quarter of an equal share,
// the share rounded to a power of two so that animated luminosities change a star's photons only
// when its share moves by a factor √2; 0 for a star without light.
std::vector<std::uint64_t> multipleScatteringBlocks(const RenderScene& scene, const MultipleScatteringParams& params);
// Star `star`'s solution for Φ_c = 1 in every channel, traced with `blocks` blocks of photons
// (their random streams from (params.seed, star, block): the same photons whatever the other stars).
MultipleScattering computeStarMultipleScattering(const RenderScene& scene, std::size_t star, std::uint64_t blocks,
                                                 const optics::PhaseFunction& phase,
                                                 const MultipleScatteringParams& params,
                                                 MultipleScatteringStats* stats = nullptr);
// Σ_s Φ_c,s perStar[s] per channel, with the scene's luminosities (perStar[s] null: a star
// without light); at least one solution, all on one grid.
MultipleScattering combineMultipleScattering(const RenderScene& scene,
                                             const std::vector<const MultipleScattering*>& perStar);

}  // namespace dustdome::render
