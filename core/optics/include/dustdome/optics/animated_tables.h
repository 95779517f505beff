#pragma once
// Scattering tables for animated albedo and anisotropy: instead of a Monte-Carlo run per frame,
// tables are computed (once, then cached on disk) on a lattice of (a, g) points and the table for
// any (a, g) is interpolated bilinearly between the four lattice tables around it. S is smooth in
// a and g, and the lattice tables are reused by every frame and every show.
#include "dustdome/optics/table_cache.h"

namespace dustdome::optics {

struct TableLattice {
    double albedoStep = 0.05;  // lattice a = 0, step, 2 step, ..., 1
    double gStep = 0.05;       // lattice g = k step with |g| ≤ 0.95 (k_maxLatticeG)

    // Throws dustdome::Error unless both steps are in (0, 0.5].
    void validate() const;
};

// Beyond this |g| the lattice stops: HG changes fast near |g| = 1, so an (a, g) with a larger |g|
// gets its own exact table (still cached).
inline constexpr double k_maxLatticeG = 0.95;

class AnimatedScatteringTables {
public:
    // base gives the grid, photons, seed and (if not Henyey-Greenstein) the phase function: a
    // tabulated phase function has no g, and only the albedo is interpolated.
    AnimatedScatteringTables(ScatteringTableCache& cache, ScatteringTableParams base,
                             TableLattice lattice = {});

    // The table for (albedo, g), on base's grid refined for the forward peak of the sharpest
    // corner (forwardPeakGrid); g is ignored for a tabulated phase function. Throws
    // dustdome::Error for albedo outside [0, 1] or |g| ≥ 1.
    ScatteringTable tableAt(double albedo, double g, Progress* progress = nullptr);

    // The lattice tables (a, g) around the point, with their bilinear weights (exposed for tests).
    struct Corner {
        double albedo, g, weight;
    };
    std::vector<Corner> corners(double albedo, double g) const;

private:
    ScatteringTableParams paramsFor(double albedo, double g, const TableGrid& grid) const;

    ScatteringTableCache& m_cache;
    ScatteringTableParams m_base;
    TableLattice m_lattice;
    bool m_hg;
};

}  // namespace dustdome::optics
