#pragma once
// The recipe of paper 000 section 4.3 for a synthetic reflection nebula: the star(s) sit in a
// low-density bubble swept clean by stellar winds; swept-up dust piles up in a shell at the
// bubble's edge where density rises sharply; beyond it density falls off exponentially; the far
// side of the volume is filled by a dense interstellar cloud; 3D Perlin noise modulates the
// scattering depth. The generator (core/volumes) turns this into a grid; show files set it
// (nebula.dust.generator).
//
// Densities are relative to the shell's peak (1.0); the nebula's V-band scattering depth per
// parsec multiplies the whole field. Lengths are fractions of the box's half-extent (the largest
// of its three), positions are in box coordinates from -1 to +1 on each axis.
#include <cstdint>

#include <glm/vec3.hpp>

namespace dustdome::scene {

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
    double noiseAmplitude = 0.6;      // relative modulation: density *= max(0, 1 + amp * noise)
    double noiseFrequency = 4.0;      // noise cycles across the box's longest edge
    int noiseOctaves = 4;             // fractal octaves
    double noisePersistence = 0.5;    // amplitude ratio between successive octaves
};

}  // namespace dustdome::scene
