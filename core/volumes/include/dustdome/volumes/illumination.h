#pragma once
// Per-star illumination (DESIGN.md "Illumination", paper 000 eq. 2): for each star and each
// pyramid level, the V-band scattering depth tau_path from the star to every voxel centre, not the
// illumination itself. The renderer forms F_c = Phi_c / (4 pi r^2) * exp(-k_c * tau_path / a) per
// channel with r exact per sample, so star colour, luminosity, R_V, albedo and a global density
// scale (which multiplies tau_path) animate without recomputing this; only moving a star or
// changing the dust does.
//
// tau_path(x) is the integral of the dust grid's trilinear sample (grid.h: clamped to the edge
// inside the box, zero outside) along the segment from the star to x. It is computed in O(N^3)
// per star by a sweep outward from the star that reuses the depths already computed, the 3D form
// of paper 001's 2D map pre-computation (its section 4, Fig. 10): see illumination.cpp.
#include "dustdome/volumes/grid.h"
#include "dustdome/volumes/pyramid.h"

#include <vector>

namespace dustdome::volumes {

// The sweep. Works for a star inside or outside the box, at a voxel centre, face or corner.
// Discretisation error: first order in the voxel size (see illumination.cpp; tested against
// rayMarchStarDepth()).
DepthGrid computeStarDepth(const DustGrid& dust, const glm::dvec3& star,
                           const MemoryBudget& budget);

// The depth along the segment from `a` to `b` (world, pc) by the midpoint rule with at least
// `samplesPerVoxel` samples per voxel length: the brute-force reference.
double rayMarchDepth(const DustGrid& dust, const glm::dvec3& a, const glm::dvec3& b,
                     double samplesPerVoxel);

// The brute-force reference for computeStarDepth(): one rayMarchDepth per voxel, O(N^4). Tests.
DepthGrid rayMarchStarDepth(const DustGrid& dust, const glm::dvec3& star, double samplesPerVoxel,
                            const MemoryBudget& budget);

// The depths of one star for every level of a pyramid.
class StarIllumination {
public:
    StarIllumination(const DustPyramid& pyramid, const glm::dvec3& star,
                     const MemoryBudget& budget);

    const glm::dvec3& star() const { return m_star; }
    int levelCount() const { return static_cast<int>(m_levels.size()); }
    const DepthGrid& level(int i) const { return m_levels.at(static_cast<std::size_t>(i)); }

private:
    glm::dvec3 m_star;
    std::vector<DepthGrid> m_levels;
};

}  // namespace dustdome::volumes
