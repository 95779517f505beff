#include "dustdome/volumes/pyramid.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <utility>

namespace dustdome::volumes {

int maxPyramidLevels(const GridDims& d) {
    int levels = 1;
    for (int n = std::max({d.nx, d.ny, d.nz}); n > 1; n = (n + 1) / 2) ++levels;
    return levels;
}

DustGrid downsample(const DustGrid& fine, const MemoryBudget& budget) {
    const GridDims f = fine.dims();
    const GridDims c{(f.nx + 1) / 2, (f.ny + 1) / 2, (f.nz + 1) / 2};
    const glm::dvec3 e = fine.voxelSize();
    // The coarse box spans 2*ceil(n/2) fine voxels from the same origin (pyramid.h).
    const Box box{fine.box().origin, 2.0 * e * glm::dvec3(c.nx, c.ny, c.nz)};
    DustGrid coarse(c, box, budget, "pyramid level");
    tbb::parallel_for(tbb::blocked_range<int>(0, c.nz), [&](const tbb::blocked_range<int>& ks) {
        for (int k = ks.begin(); k != ks.end(); ++k)
            for (int j = 0; j < c.ny; ++j)
                for (int i = 0; i < c.nx; ++i) {
                    // Paper 000 section 4.2: average the 8 fine voxels; fine voxels beyond an odd
                    // edge are empty space and count as zero.
                    double sum = 0.0;
                    for (int dk = 0; dk < 2; ++dk)
                        for (int dj = 0; dj < 2; ++dj)
                            for (int di = 0; di < 2; ++di) {
                                const int fi = 2 * i + di, fj = 2 * j + dj, fk = 2 * k + dk;
                                if (fi < f.nx && fj < f.ny && fk < f.nz)
                                    sum += static_cast<double>(fine.at(fi, fj, fk));
                            }
                    coarse.at(i, j, k) = static_cast<float>(sum / 8.0);
                }
    });
    return coarse;
}

DustPyramid::DustPyramid(DustGrid level0, int levelCount, const MemoryBudget& budget) {
    const int most = maxPyramidLevels(level0.dims());
    if (levelCount < 1 || levelCount > most)
        throw Error("pyramid: " + std::to_string(levelCount) + " levels asked for a " +
                    level0.dims().str() + " volume, which has 1 to " + std::to_string(most) +
                    " (halving down to one voxel)");
    m_levels.reserve(static_cast<std::size_t>(levelCount));
    m_levels.push_back(std::move(level0));
    for (int i = 1; i < levelCount; ++i) m_levels.push_back(downsample(m_levels.back(), budget));
}

}  // namespace dustdome::volumes
