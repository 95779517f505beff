#include "dustdome/optics/animated_tables.h"

#include "dustdome/base/error.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace dustdome::optics {

void TableLattice::validate() const {
    for (double s : {albedoStep, gStep})
        if (!(s > 0.0 && s <= 0.5)) {
            char buf[96];
            std::snprintf(buf, sizeof buf, "table lattice step %g must be in (0, 0.5]", s);
            throw Error(buf);
        }
}

AnimatedScatteringTables::AnimatedScatteringTables(ScatteringTableCache& cache,
                                                   ScatteringTableParams base, TableLattice lattice)
    : m_cache(cache), m_base(std::move(base)), m_lattice(lattice) {
    m_lattice.validate();
    m_base.validate();
    m_hg = dynamic_cast<const HenyeyGreenstein*>(m_base.phase.get()) != nullptr;
}

ScatteringTableParams AnimatedScatteringTables::paramsFor(double albedo, double g, const TableGrid& grid) const {
    ScatteringTableParams p = m_base;
    p.grid = grid;
    p.albedo = albedo;
    if (m_hg) p.phase = std::make_shared<HenyeyGreenstein>(g);
    return p;
}

namespace {
// Lattice node i: i·step, snapped to 12 decimals so that 6 × 0.1 is the 0.6 a show writes (the
// cache key holds the exact double), and at most 1.
double node(int i, double step) {
    return std::min(std::round(i * step * 1e12) / 1e12, 1.0);
}

// The lattice nodes around x (node i for i in [lo, hi]) and the weight t of the upper one.
struct Bracket {
    double x0, x1, t;
};
Bracket bracket(double x, double step, int lo, int hi) {
    int i = std::clamp(int(std::floor(x / step)), lo, hi - 1);
    if (x >= node(i + 1, step)) i = std::min(i + 1, hi - 1);  // x/step rounded down past a node
    const double x0 = node(i, step), x1 = node(i + 1, step);
    double t = std::clamp((x - x0) / (x1 - x0), 0.0, 1.0);
    // Land exactly on a node when x is one (up to rounding), so that a lattice value gets the
    // lattice table itself.
    if (t < 1e-9) t = 0.0;
    if (t > 1.0 - 1e-9) t = 1.0;
    return {x0, x1, t};
}
}  // namespace

std::vector<AnimatedScatteringTables::Corner> AnimatedScatteringTables::corners(double albedo,
                                                                                double g) const {
    if (!std::isfinite(albedo) || albedo < 0.0 || albedo > 1.0) {
        char buf[96];
        std::snprintf(buf, sizeof buf, "albedo %g must be between 0 and 1", albedo);
        throw Error(buf);
    }
    const int aNodes = int(std::ceil(1.0 / m_lattice.albedoStep - 1e-9));
    const Bracket a = bracket(albedo, m_lattice.albedoStep, 0, aNodes);
    std::vector<Corner> out;
    auto addA = [&](double gv, double wg) {
        if (a.t < 1.0) out.push_back({a.x0, gv, (1.0 - a.t) * wg});
        if (a.t > 0.0) out.push_back({a.x1, gv, a.t * wg});
    };
    if (!m_hg) {
        addA(0.0, 1.0);
        return out;
    }
    HenyeyGreenstein check(g);  // validates |g| < 1
    (void)check;
    const int gMax = int(std::floor(k_maxLatticeG / m_lattice.gStep + 1e-9));
    if (std::fabs(g) > node(gMax, m_lattice.gStep)) {
        addA(g, 1.0);  // beyond the lattice: this g exactly
        return out;
    }
    const Bracket b = bracket(g, m_lattice.gStep, -gMax, gMax);
    if (b.t < 1.0) addA(b.x0, 1.0 - b.t);
    if (b.t > 0.0) addA(b.x1, b.t);
    return out;
}

ScatteringTable AnimatedScatteringTables::tableAt(double albedo, double g, Progress* progress) {
    const std::vector<Corner> cs = corners(albedo, g);
    // Every corner on the grid of the most forward-peaked one (forwardPeakGrid), so that their
    // bins add one to one and the blend has the bins the sharper peak needs.
    double gPeak = -1.0;
    for (const Corner& c : cs) gPeak = std::max(gPeak, c.g);
    const TableGrid grid =
        m_hg ? forwardPeakGrid(m_base.grid, HenyeyGreenstein(gPeak)) : forwardPeakGrid(m_base.grid, *m_base.phase);
    std::vector<double> v(grid.size(), 0.0), e(grid.size(), 0.0);
    for (const Corner& c : cs) {
        auto t = m_cache.get(paramsFor(c.albedo, c.g, grid), nullptr, progress);
        for (std::size_t i = 0; i < v.size(); ++i) {
            v[i] += c.weight * double(t->values()[i]);
            // Errors of independent corner tables add in quadrature with the weights.
            e[i] += c.weight * c.weight * double(t->standardErrors()[i]) *
                    double(t->standardErrors()[i]);
        }
    }
    std::vector<float> vf(v.size()), ef(v.size());
    for (std::size_t i = 0; i < v.size(); ++i) {
        vf[i] = float(v[i]);
        ef[i] = float(std::sqrt(e[i]));
    }
    return ScatteringTable(grid, std::move(vf), std::move(ef));
}

}  // namespace dustdome::optics
