#pragma once
// The recipe of paper 000 section 4.3 for a synthetic reflection nebula: the star(s) sit in a
// low-density bubble swept clean by stellar winds; swept-up dust piles up in a shell at the
// bubble's edge where density rises sharply; beyond it density falls off exponentially; the far
// side of the volume is filled by a dense interstellar cloud; 3D Perlin noise modulates the
// scattering depth. To these issue 22 adds a dense globule, turbulence that makes filaments and
// sheets (ridged and domain-warped fractal noise with lognormal statistics) and a soft fall-off
// at the box's faces. The generator (core/volumes) turns this into a grid; show files set it
// (nebula.dust.generator), starting from a named recipe (namedRecipe below).
//
// Densities are relative to the shell's peak (1.0); the nebula's V-band scattering depth per
// parsec multiplies the whole field. Lengths are fractions of the box's half-extent (the largest
// of its three), positions are in box coordinates from -1 to +1 on each axis.
//
// The field (core/volumes/src/generator.cpp):
//   density = edge(x) * [smooth shell/cloud profile + globule] * exp(amp * n(x) - amp^2 / 2)
// with n of zero mean and unit RMS over the box, so that ln(density / smooth) has standard
// deviation noiseAmplitude (lognormal statistics, as in turbulent interstellar gas).
#include <cstdint>
#include <span>
#include <string>
#include <string_view>

#include <glm/vec3.hpp>

namespace dustdome::scene {

// The defaults are the `bubble` recipe.
struct DustGeneratorRecipe {
    int resolution = 128;             // voxels along the box's longest edge
    std::uint32_t seed = 1;           // Perlin noise permutation seed
    glm::dvec3 center{0.0};           // bubble centre, box coordinates in [-1, 1]
    double bubbleRadius = 0.35;       // inner radius of the shell
    double bubbleDensity = 0.02;      // relative density inside the bubble
    double shellThickness = 0.08;     // width of the swept-up shell's sharp rise (to the peak 1.0)
    double falloffLength = 0.2;       // e-folding length of the density beyond the shell
    glm::dvec3 cloudDirection{0.0, 0.0, -1.0};  // from the centre toward the dense far side
    double cloudDistance = 0.45;      // distance from the centre to the cloud's front
    double cloudEdgeWidth = 0.05;     // width of the front (half density at cloudDistance)
    double cloudDensity = 3.0;        // relative density of the far-side cloud
    glm::dvec3 globuleCenter{0.0, 0.0, 0.3};  // the dense globule's centre, box coordinates
    double globuleRadius = 0.12;      // its radius: density falls to 0 there
    double globuleDensity = 0.0;      // its central relative density (0: no globule)
    double noiseAmplitude = 1.4;      // standard deviation of ln(density) due to the noise
    double noiseFrequency = 2.5;      // noise cycles across the box's longest edge
    int noiseOctaves = 5;             // fractal octaves
    double noisePersistence = 0.55;   // amplitude ratio between successive octaves
    double noiseRidge = 0.5;          // 0: fBm (clumps), 1: ridged noise (sheets and filaments)
    double noiseWarp = 0.6;           // domain warp: displacement in base-noise cycles
    double edgeFalloff = 0.15;        // width of the soft ramp to 0 at the box's faces (0: none)
};

// The named recipes, in the order the docs list them: "bubble" (the defaults above), "filaments",
// "globule", "cavity" (docs/volumes.md describes each).
std::span<const std::string> recipeNames();

// The recipe of that name; dustdome::Error for an unknown name, with a suggestion:
// "unknown generator recipe 'filament' (did you mean 'filaments'?); known: bubble, ...".
DustGeneratorRecipe namedRecipe(std::string_view name);

}  // namespace dustdome::scene
