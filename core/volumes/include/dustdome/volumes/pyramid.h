#pragma once
// The mip pyramid of paper 000 section 4.2 for wide-range multiple scattering (DESIGN.md
// "Multiple scattering"): level i+1 averages 8 voxels of level i, and its per-voxel depth is twice
// that average because its voxel edge is twice as long. Grids store depth per parsec, so the
// stored value is the plain average and the doubling comes from voxelLength() (grid.h).
//
// Odd sizes: a level of n voxels along an axis gives ceil(n/2) coarse voxels; the coarse box keeps
// the fine origin and grows to 2*ceil(n/2) fine voxels, the missing fine voxel counting as empty
// space (the dust outside a box is zero, grid.h). Voxel edges then exactly double at every level,
// and the dust content (dustContent(), the integral of depth per parsec over the volume) is
// conserved exactly, so the total depth through the nebula is the same at every level.
#include "dustdome/volumes/grid.h"

#include <vector>

namespace dustdome::volumes {

// The most levels a grid supports (level 0 included): halving until every axis has one voxel.
int maxPyramidLevels(const GridDims& dims);

// Level i+1 from level i.
DustGrid downsample(const DustGrid& fine, const MemoryBudget& budget);

class DustPyramid {
public:
    // levelCount >= 1 levels including level 0 (`level0`: move the dust in to keep one copy).
    // Throws dustdome::Error if levelCount exceeds maxPyramidLevels(level0.dims()).
    DustPyramid(DustGrid level0, int levelCount, const MemoryBudget& budget);

    int levelCount() const { return static_cast<int>(m_levels.size()); }
    const DustGrid& level(int i) const { return m_levels.at(static_cast<std::size_t>(i)); }

private:
    std::vector<DustGrid> m_levels;
};

}  // namespace dustdome::volumes
