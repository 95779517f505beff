#pragma once
// The nebula generator of paper 000 section 4.3 (scene::DustGeneratorRecipe documents every
// parameter): a low-density bubble around the star(s), a swept-up shell whose density rises
// sharply at the bubble's edge, an exponential fall-off beyond it, a dense cloud filling the far
// side, an optional dense globule, and lognormal turbulence (fBm and ridged Perlin noise,
// perlin.h, domain-warped) multiplying the scattering depth, all faded to 0 at the box's faces.
// Deterministic for a seed: each voxel is a pure function of the recipe and its position, whatever
// the thread count.
#include "dustdome/scene/generator_recipe.h"
#include "dustdome/volumes/grid.h"
#include "dustdome/volumes/perlin.h"

namespace dustdome::volumes {

// Throws dustdome::Error naming the first bad parameter, e.g.
// "generator: shellThickness must be > 0 (got -0.1)".
void validateRecipe(const scene::DustGeneratorRecipe& recipe);

// Voxel counts for a recipe in a box: `resolution` along the longest edge, the other axes in
// proportion (rounded, at least 1), so voxels are as close to cubic as the box allows.
GridDims generatorDims(const scene::DustGeneratorRecipe& recipe, const Box& box);

// The continuous relative density field of a recipe in a box (1.0 = the shell's peak); the grid
// samples it at voxel centres, so grids of any resolution sample the same nebula.
class NebulaDensity {
public:
    NebulaDensity(const scene::DustGeneratorRecipe& recipe, const Box& box);  // validates
    double operator()(const glm::dvec3& world) const;
    // The same without the noise factor (the edge fall-off included).
    double smooth(const glm::dvec3& world) const;
    // The fall-off to 0 at the box's faces alone, in [0, 1] (1 deeper than edgeFalloff).
    double edge(const glm::dvec3& world) const;
    // operator() at `count` points sharing y and z (a row of voxels along x), bit for bit.
    void row(const glm::dvec3* world, int count, double* out) const;

private:
    glm::dvec3 noiseCoordinates(const glm::dvec3& world) const;
    double rawNoise(const glm::dvec3& q) const;  // before normalization
    // rawNoise given the warp field's value w at q.
    double warpedNoise(const glm::dvec3& q, const glm::dvec3& w) const;
    double lognormal(double raw) const;  // the noise's factor on the density

    scene::DustGeneratorRecipe m_recipe;
    Box m_box;
    PerlinNoise m_noise;
    glm::dvec3 m_center;    // world (pc)
    double m_halfExtent;    // the largest half-extent of the box (pc): the recipe's length unit
    glm::dvec3 m_cloudDir;  // unit
    glm::dvec3 m_globuleCenter;  // world (pc)
    bool m_noiseOn = false;
    double m_noiseMean = 0.0, m_noiseInvRms = 0.0;  // the raw noise's over the box
};

// Samples the recipe at every voxel centre and multiplies by depthPerParsec (the V-band
// scattering depth per parsec of the shell's peak), giving a DustGrid in tau_sct/pc.
DustGrid generateNebula(const scene::DustGeneratorRecipe& recipe, const Box& box,
                        double depthPerParsec, const MemoryBudget& budget);

}  // namespace dustdome::volumes
