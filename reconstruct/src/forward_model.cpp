#include "dustdome/reconstruct/forward_model.h"

#include "dustdome/base/check.h"
#include "dustdome/base/error.h"
#include "dustdome/optics/phase_function.h"

#include <tbb/parallel_for.h>

#include <glm/geometric.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>

namespace dustdome::reconstruct {

namespace {

// Bilinear weights between cell centres, clamped to the edge cells inside the map, nothing
// outside (volumes::AxisymmetricMap::sample). Returns false outside the map.
struct Bilinear {
    std::size_t index[4];
    double weight[4];
};

bool bilinear(int nr, int nz, double radius, double halfHeight, double r, double z, Bilinear& b) {
    if (r < 0.0 || r > radius || z < -halfHeight || z > halfHeight) return false;
    const double u = std::clamp(r / radius * nr - 0.5, 0.0, nr - 1.0);
    const double v = std::clamp((z + halfHeight) / (2.0 * halfHeight) * nz - 0.5, 0.0, nz - 1.0);
    const int i0 = std::min(static_cast<int>(u), std::max(nr - 2, 0));
    const int j0 = std::min(static_cast<int>(v), std::max(nz - 2, 0));
    const int i1 = std::min(i0 + 1, nr - 1), j1 = std::min(j0 + 1, nz - 1);
    const double wu = u - i0, wv = v - j0;
    const auto at = [nr](int i, int j) {
        return std::size_t(i) + std::size_t(nr) * std::size_t(j);
    };
    b.index[0] = at(i0, j0);
    b.index[1] = at(i1, j0);
    b.index[2] = at(i0, j1);
    b.index[3] = at(i1, j1);
    b.weight[0] = (1.0 - wu) * (1.0 - wv);
    b.weight[1] = wu * (1.0 - wv);
    b.weight[2] = (1.0 - wu) * wv;
    b.weight[3] = wu * wv;
    return true;
}

bool bilinear(const Map& m, double r, double z, Bilinear& b) {
    return bilinear(m.nr, m.nz, m.radius, m.halfHeight, r, z, b);
}

double dot(const Bilinear& b, const std::vector<double>& v) {
    return b.weight[0] * v[b.index[0]] + b.weight[1] * v[b.index[1]] + b.weight[2] * v[b.index[2]] +
           b.weight[3] * v[b.index[3]];
}

// The radial segment from the star (r = z = 0) to the centre of cell (ir, iz) by the midpoint
// rule (paper 001 Fig. 10): f(bilinear weights, step length) for each sample inside the map.
template <class F>
void forEachRadialSample(int nr, int nz, double radius, double halfHeight, double stepCells,
                         int ir, int iz, F&& f) {
    const double cellR = radius / nr, cellZ = 2.0 * halfHeight / nz;
    const double rc = (ir + 0.5) * cellR, zc = -halfHeight + (iz + 0.5) * cellZ;
    const double h = stepCells * std::min(cellR, cellZ);
    const int steps = std::max(1, static_cast<int>(std::ceil(std::hypot(rc, zc) / h)));
    const double ds = std::hypot(rc, zc) / steps;
    Bilinear b;
    for (int k = 0; k < steps; ++k) {
        const double t = (k + 0.5) / steps;
        if (bilinear(nr, nz, radius, halfHeight, t * rc, t * zc, b)) f(b, ds);
    }
}

// The transpose of starDepth(): d(loss)/d(dust) from d(loss)/d(τ*) at the cell centres.
void starDepthAdjoint(const Map& dust, double stepCells, const std::vector<double>& gDepth,
                      std::vector<double>& gDust) {
    for (int iz = 0; iz < dust.nz; ++iz)
        for (int ir = 0; ir < dust.nr; ++ir) {
            const double gt = gDepth[std::size_t(ir) + std::size_t(dust.nr) * std::size_t(iz)];
            if (gt == 0.0) continue;
            forEachRadialSample(dust.nr, dust.nz, dust.radius, dust.halfHeight, stepCells, ir, iz,
                                [&](const Bilinear& b, double ds) {
                                    for (int c = 0; c < 4; ++c)
                                        gDust[b.index[c]] += gt * ds * b.weight[c];
                                });
        }
}

// A bilinear sample of a map through a plan sample.
struct PlanBilinear {
    std::size_t i00, i10, i01, i11;
    double w00, w10, w01, w11;
    PlanBilinear(const RayPlan::Sample& s, std::size_t strideR, std::size_t strideZ)
        : i00(s.cell),
          i10(s.cell + strideR),
          i01(s.cell + strideZ),
          i11(s.cell + strideR + strideZ) {
        const double wr = double(s.wr), wz = double(s.wz);
        w00 = (1.0 - wr) * (1.0 - wz);
        w10 = wr * (1.0 - wz);
        w01 = (1.0 - wr) * wz;
        w11 = wr * wz;
    }
    double of(const std::vector<double>& v) const {
        return w00 * v[i00] + w10 * v[i10] + w01 * v[i01] + w11 * v[i11];
    }
    void scatter(double g, std::vector<double>& out) const {
        out[i00] += g * w00;
        out[i10] += g * w10;
        out[i01] += g * w01;
        out[i11] += g * w11;
    }
};

// The maps' values a march needs: gas, dust and τ* at the cell centres.
struct MarchInputs {
    const Nebula& nebula;
    ModelScalars scalars;  // the nebula's, or those solved for (lossAndGradient)
    const RayPlan& plan;
    ModelTerms terms;
    // Full only: τ* and the starlight's attenuation E = exp(-k_d τ*/a) at the cell centres,
    // sampled bilinearly like the maps (paper 001 section 4, Fig. 10: the attenuation "can be
    // fully determined within the 2D map, which is then rotated around the symmetry axis").
    std::vector<double> depth, attenuation;
    MarchInputs(const Nebula& n, const RayPlan& p, ModelTerms t, const StarDepthOperator* d)
        : nebula(n), scalars(n.scalars), plan(p), terms(t) {
        if (t != ModelTerms::Full) return;
        if (d) {
            DD_CHECK(d->fits(n.dust));
            depth = d->apply(n.dust.values);
        } else {
            depth = starDepth(n.dust, p.stepCells()).values;
        }
        attenuation.resize(depth.size());
        for (std::size_t c = 0; c < depth.size(); ++c)
            attenuation[c] = std::exp(-n.scalars.dustScale * depth[c] / n.optics.albedo);
    }
};

// k_e's lower bound: the scale of a fixed map must stay positive, or its map is switched off.
constexpr double k_minEmissionScale = 1e-6;

// The pixel's radiance in its two linear parts: L = k_e emission + Φ scattered, with emission
// = ∫ T g ds and scattered = ∫ T k_d d p(μ)/(2π) 1/(4πρ²) exp(-k_d τ*/a) ds (both independent of
// k_e and Φ).
struct RadianceParts {
    double emission = 0.0, scattered = 0.0;
};

RadianceParts marchForward(const MarchInputs& m, int pixel) {
    const RayPlan& plan = m.plan;
    const ModelScalars& k = m.scalars;
    const double a = m.nebula.optics.albedo, ds = plan.step(pixel);
    const auto& gas = m.nebula.gas.values;
    RadianceParts L;
    double P = 1.0;  // exp(-C): the transmittance from the camera to the step's start
    for (std::size_t j = plan.begin(pixel); j < plan.end(pixel); ++j) {
        const RayPlan::Sample& s = plan.samples()[j];
        const PlanBilinear b(s, plan.strideR(), plan.strideZ());
        if (m.terms == ModelTerms::EmissionOnly) {
            L.emission += b.of(gas) * ds;  // paper 001 eq. 4 / 5
            continue;
        }
        // Paper 001 eq. 1 and 2 by the midpoint rule: T at the step's centre.
        const double dust = b.of(m.nebula.dust.values);
        const double kappa = k.dustScale * dust / a;
        const double h = kappa > 0.0 ? std::exp(-0.5 * kappa * ds) : 1.0;  // half a step's T
        const double T = P * h;
        L.emission += T * b.of(gas) * ds;
        L.scattered += T * k.dustScale * dust * double(s.phaseFlux) * b.of(m.attenuation) * ds;
        P *= h * h;
    }
    return L;
}

// min Σ w (k_e e + Φ s - t)² over the scalars `solve` frees (the others as given), k_e and Φ
// non-negative: the normal equations, and where the joint solution leaves the bounds, the best
// of the solutions with one scalar at its bound.
void solveLinearScalars(const std::vector<RadianceParts>& parts, const std::vector<double>& target,
                        const std::vector<double>& weights, LinearScalars solve,
                        ModelScalars& k) {
    double ee = 0.0, es = 0.0, ss = 0.0, et = 0.0, st = 0.0;
    for (std::size_t i = 0; i < parts.size(); ++i) {
        const double w = weights[i], e = parts[i].emission, sc = parts[i].scattered;
        ee += w * e * e;
        es += w * e * sc;
        ss += w * sc * sc;
        et += w * e * target[i];
        st += w * sc * target[i];
    }
    // Each alone, the other fixed: clamped at its bound.
    const auto emissionGiven = [&](double phi) {
        return ee > 0.0 ? std::max(k_minEmissionScale, (et - phi * es) / ee) : k.emissionScale;
    };
    const auto starGiven = [&](double ke) {
        return ss > 0.0 ? std::max(0.0, (st - ke * es) / ss) : k.starLuminosity;
    };
    if (solve.emissionScale && solve.starLuminosity) {
        const double det = ee * ss - es * es;
        const double ke = det > 0.0 ? (et * ss - st * es) / det : -1.0;
        const double phi = det > 0.0 ? (st * ee - et * es) / det : -1.0;
        if (ke >= k_minEmissionScale && phi >= 0.0) {
            k.emissionScale = ke;
            k.starLuminosity = phi;
            return;
        }
        // On the boundary: the better of Φ = 0 and k_e at its bound.
        const auto loss = [&](double a, double b) {
            return a * a * ee + 2.0 * a * b * es + b * b * ss - 2.0 * a * et - 2.0 * b * st;
        };
        const double ke0 = emissionGiven(0.0), phi0 = starGiven(k_minEmissionScale);
        if (loss(ke0, 0.0) <= loss(k_minEmissionScale, phi0)) {
            k.emissionScale = ke0;
            k.starLuminosity = 0.0;
        } else {
            k.emissionScale = k_minEmissionScale;
            k.starLuminosity = phi0;
        }
    } else if (solve.emissionScale) {
        k.emissionScale = emissionGiven(k.starLuminosity);
    } else if (solve.starLuminosity) {
        k.starLuminosity = starGiven(k.emissionScale);
    }
}

struct GradientAccumulator {
    std::vector<double> gas, dust, attenuation;
    double emissionScale = 0.0, dustScale = 0.0, starLuminosity = 0.0;
    explicit GradientAccumulator(std::size_t n) : gas(n, 0.0), dust(n, 0.0), attenuation(n, 0.0) {}
};

// One ray sample as the forward pass leaves it for the backward pass.
struct StoredSample {
    double gas = 0.0, dust = 0.0, E = 0.0;
    double T = 0.0, scattered = 0.0, contribution = 0.0;
};

// The forward pass of marchForward, keeping every sample for the adjoint.
double marchForwardStored(const MarchInputs& m, int pixel, std::vector<StoredSample>& out) {
    const RayPlan& plan = m.plan;
    out.clear();
    const ModelScalars& k = m.scalars;
    const double a = m.nebula.optics.albedo, ds = plan.step(pixel);
    double L = 0.0, P = 1.0;
    for (std::size_t j = plan.begin(pixel); j < plan.end(pixel); ++j) {
        const RayPlan::Sample& s = plan.samples()[j];
        const PlanBilinear b(s, plan.strideR(), plan.strideZ());
        StoredSample st;
        st.gas = b.of(m.nebula.gas.values);
        if (m.terms == ModelTerms::EmissionOnly) {
            st.contribution = k.emissionScale * st.gas * ds;
        } else {
            st.dust = b.of(m.nebula.dust.values);
            st.E = b.of(m.attenuation);
            const double kappa = k.dustScale * st.dust / a;
            const double h = kappa > 0.0 ? std::exp(-0.5 * kappa * ds) : 1.0;
            st.scattered =
                k.dustScale * st.dust * double(s.phaseFlux) * k.starLuminosity * st.E;
            st.T = P * h;
            st.contribution = st.T * (k.emissionScale * st.gas + st.scattered) * ds;
            P *= h * h;
        }
        L += st.contribution;
        out.push_back(st);
    }
    return L;
}

// The adjoint of marchForward for one pixel from its stored samples, given its radiance L and
// λ = ∂E/∂L. The attenuation's gradient is left at the cells (GradientAccumulator::attenuation)
// for lossAndGradient to carry through E = exp(-k_d τ*/a) and τ* = S d.
void marchBackward(const MarchInputs& m, int pixel, const std::vector<StoredSample>& samples,
                   double L, double lambda, GradientAccumulator& g) {
    const RayPlan& plan = m.plan;
    const ModelScalars& k = m.scalars;
    const double a = m.nebula.optics.albedo, ds = plan.step(pixel);
    double before = 0.0;
    std::size_t j = plan.begin(pixel);
    for (const StoredSample& st : samples) {
        const RayPlan::Sample& s = plan.samples()[j++];
        const PlanBilinear b(s, plan.strideR(), plan.strideZ());
        const double phaseFlux = s.phaseFlux;
        if (m.terms == ModelTerms::EmissionOnly) {
            const double gq = lambda * ds;
            b.scatter(gq * k.emissionScale, g.gas);
            g.emissionScale += gq * st.gas;
            continue;
        }
        const double E = st.E, T = st.T, contribution = st.contribution;
        // κ_i dims its own sample by half a step and every later sample by a whole step.
        const double after = L - before - contribution;
        const double gKappa = -lambda * ds * (after + 0.5 * contribution);
        const double gq = lambda * T * ds;

        b.scatter(gq * k.emissionScale, g.gas);
        g.emissionScale += gq * st.gas;
        const double gDust =
            gq * k.dustScale * phaseFlux * k.starLuminosity * E + gKappa * k.dustScale / a;
        b.scatter(gDust, g.dust);
        b.scatter(gq * k.dustScale * st.dust * phaseFlux * k.starLuminosity, g.attenuation);
        g.starLuminosity += gq * k.dustScale * st.dust * phaseFlux * E;
        g.dustScale += gq * st.dust * phaseFlux * k.starLuminosity * E + gKappa * st.dust / a;
        before += contribution;
    }
}

void checkInputs(const Nebula& n, const RayPlan& plan, ModelTerms terms) {
    DD_CHECK(n.gas.nr > 0 && n.gas.nz > 0 && n.gas.size() == std::size_t(n.gas.nr) * n.gas.nz);
    DD_CHECK(plan.fits(n));
    if (terms == ModelTerms::Full) {
        DD_CHECK(n.dust.nr == n.gas.nr && n.dust.nz == n.gas.nz && n.dust.radius == n.gas.radius &&
                 n.dust.halfHeight == n.gas.halfHeight);
        DD_CHECK(n.dust.size() == n.gas.size());
        DD_CHECK(n.optics.albedo > 0.0);
    }
}

// Row blocks with their own accumulators, summed in order: deterministic for any thread count.
constexpr int k_maxRowBlocks = 32;

}  // namespace

double Map::sample(double r, double z) const {
    Bilinear b;
    return bilinear(*this, r, z, b) ? dot(b, values) : 0.0;
}

Map Map::resampled(int newNr, int newNz) const {
    Map out(newNr, newNz, radius, halfHeight);
    for (int iz = 0; iz < newNz; ++iz)
        for (int ir = 0; ir < newNr; ++ir)
            out.at(ir, iz) =
                sample((ir + 0.5) * out.cellR(), -halfHeight + (iz + 0.5) * out.cellZ());
    return out;
}

volumes::AxisymmetricMap Map::toVolumesMap() const {
    volumes::AxisymmetricMap m;
    m.nr = nr;
    m.nz = nz;
    m.radius = radius;
    m.halfHeight = halfHeight;
    m.values.reserve(values.size());
    for (double v : values) m.values.push_back(static_cast<float>(std::max(0.0, v)));
    return m;
}

RayPlan::RayPlan(const Nebula& nebula, const ImageGeometry& geometry, const MarchOptions& options)
    : RayPlan(geometry, nebula.gas.nr, nebula.gas.nz, nebula.gas.radius, nebula.gas.halfHeight,
              nebula.optics.g, options) {}

RayPlan::RayPlan(const ImageGeometry& geometry, int nr, int nz, double radius, double halfHeight,
                 double g, const MarchOptions& options)
    : m_geometry(geometry),
      m_nr(nr),
      m_nz(nz),
      m_radius(radius),
      m_halfHeight(halfHeight),
      m_g(g),
      m_stepCells(options.stepCells) {
    DD_CHECK(geometry.width > 0 && geometry.height > 0 && geometry.pixelSize > 0.0);
    DD_CHECK(nr > 0 && nz > 0 && radius > 0.0 && halfHeight > 0.0);
    // Clamped bilinear (bilinear() above): the +r and +z neighbours exist unless the map is one
    // cell across, where their weight is 0.
    m_strideR = nr > 1 ? 1 : 0;
    m_strideZ = nz > 1 ? std::size_t(nr) : 0;
    volumes::AxisymmetricPlacement placement;
    placement.inclinationDeg = geometry.inclinationDeg;
    placement.orientationDeg = geometry.orientationDeg;
    const glm::dvec3 axis = placement.axis();
    const double boundingRadius = std::hypot(radius, halfHeight);
    const double cell = std::min(radius / nr, 2.0 * halfHeight / nz);
    const double step = options.stepCells * cell;
    const double minRho2 = std::pow(options.minStarDistanceCells * cell, 2);
    const optics::HenyeyGreenstein phase(g);
    const int pixels = geometry.width * geometry.height;
    // Rows in parallel, each into its own list, joined in order.
    std::vector<std::vector<Sample>> perRow(std::size_t(geometry.height));
    std::vector<std::size_t> count(std::size_t(pixels), 0);
    m_step.assign(std::size_t(pixels), 0.0);
    tbb::parallel_for(0, geometry.height, [&](int y) {
        auto& row = perRow[std::size_t(y)];
        for (int x = 0; x < geometry.width; ++x) {
            const int i = y * geometry.width + x;
            // The pixel's ray through the map's bounding sphere, toward the camera at +Z.
            const double X = (x + 0.5 - geometry.centerX) * geometry.pixelSize;
            const double Y = -(y + 0.5 - geometry.centerY) * geometry.pixelSize;
            const double b2 = boundingRadius * boundingRadius - X * X - Y * Y;
            if (!(b2 > 0.0)) continue;
            const double half = std::sqrt(b2);
            const int steps = std::max(1, static_cast<int>(std::ceil(2.0 * half / step)));
            const double ds = 2.0 * half / steps;
            m_step[std::size_t(i)] = ds;
            const std::size_t before = row.size();
            for (int k = 0; k < steps; ++k) {
                const glm::dvec3 p(X, Y, half - (k + 0.5) * ds);
                const double hz = glm::dot(p, axis);
                const double rho2 = glm::dot(p, p);
                const double r = std::sqrt(std::max(0.0, rho2 - hz * hz));
                Bilinear bl;
                if (!bilinear(nr, nz, radius, halfHeight, r, hz, bl)) continue;
                const double rho = std::sqrt(rho2);
                const double mu = rho > 0.0 ? p.z / rho : 0.0;  // star → x against x → camera
                Sample s;
                s.cell = std::uint32_t(bl.index[0]);
                s.wr = float(bl.weight[1] + bl.weight[3]);
                s.wz = float(bl.weight[2] + bl.weight[3]);
                // DESIGN.md "Table normalization": thin-voxel scattering τ p(μ)/(2π); flux
                // Φ/(4πρ²).
                s.phaseFlux = float(phase.pdf(mu) / (2.0 * std::numbers::pi) /
                                    (4.0 * std::numbers::pi * std::max(rho2, minRho2)));
                row.push_back(s);
            }
            count[std::size_t(i)] = row.size() - before;
        }
    });
    m_first.assign(std::size_t(pixels) + 1, 0);
    for (int i = 0; i < pixels; ++i)
        m_first[std::size_t(i) + 1] = m_first[std::size_t(i)] + count[std::size_t(i)];
    m_samples.reserve(m_first.back());
    for (const auto& row : perRow) m_samples.insert(m_samples.end(), row.begin(), row.end());
    DD_CHECK(m_samples.size() == m_first.back());
}

bool RayPlan::fits(const Nebula& n) const {
    return n.gas.nr == m_nr && n.gas.nz == m_nz && n.gas.radius == m_radius &&
           n.gas.halfHeight == m_halfHeight && n.optics.g == m_g;
}

ProjectionMatrix::ProjectionMatrix(const RayPlan& plan)
    : m_cells(plan.cells()), m_width(plan.geometry().width) {
    const int height = plan.geometry().height, width = plan.geometry().width;
    const int blocks = std::min(height, k_maxRowBlocks);
    const std::size_t cells = m_cells;
    struct Block {
        std::vector<std::size_t> count;  // per pixel
        std::vector<std::uint32_t> cell;
        std::vector<float> weight;
    };
    std::vector<Block> perBlock(static_cast<std::size_t>(blocks));
    tbb::parallel_for(0, blocks, [&](int bi) {
        const int y0 = height * bi / blocks, y1 = height * (bi + 1) / blocks;
        std::vector<double> dense(cells, 0.0);  // one pixel's row
        std::vector<std::uint32_t> touched;
        Block& out = perBlock[std::size_t(bi)];
        for (int i = y0 * width; i < y1 * width; ++i) {
            const double ds = plan.step(i);
            for (std::size_t j = plan.begin(i); j < plan.end(i); ++j) {
                const PlanBilinear b(plan.samples()[j], plan.strideR(), plan.strideZ());
                for (const auto& [c, w] : {std::pair{b.i00, b.w00}, std::pair{b.i10, b.w10},
                                           std::pair{b.i01, b.w01}, std::pair{b.i11, b.w11}}) {
                    if (w == 0.0) continue;
                    if (dense[c] == 0.0) touched.push_back(std::uint32_t(c));
                    dense[c] += w * ds;
                }
            }
            for (std::uint32_t c : touched) {
                out.cell.push_back(c);
                out.weight.push_back(float(dense[c]));
                dense[c] = 0.0;
            }
            out.count.push_back(touched.size());
            touched.clear();
        }
    });
    m_row.assign(std::size_t(plan.pixels()) + 1, 0);
    std::size_t i = 0;
    for (const Block& b : perBlock)
        for (std::size_t n : b.count) {
            m_row[i + 1] = m_row[i] + n;
            ++i;
        }
    DD_CHECK(i == std::size_t(plan.pixels()));
    m_cell.reserve(m_row.back());
    m_weight.reserve(m_row.back());
    for (const Block& b : perBlock) {
        m_cell.insert(m_cell.end(), b.cell.begin(), b.cell.end());
        m_weight.insert(m_weight.end(), b.weight.begin(), b.weight.end());
    }
}

std::vector<double> ProjectionMatrix::apply(const std::vector<double>& map) const {
    DD_CHECK(map.size() == m_cells);
    std::vector<double> img(std::size_t(pixels()), 0.0);
    tbb::parallel_for(0, pixels(), [&](int i) {
        double L = 0.0;
        for (std::size_t k = m_row[std::size_t(i)]; k < m_row[std::size_t(i) + 1]; ++k)
            L += double(m_weight[k]) * map[m_cell[k]];
        img[std::size_t(i)] = L;
    });
    return img;
}

std::vector<double> ProjectionMatrix::diagonal() const {
    std::vector<double> d(m_cells, 0.0);
    for (std::size_t k = 0; k < m_cell.size(); ++k)
        d[m_cell[k]] += double(m_weight[k]) * double(m_weight[k]);
    return d;
}

LossAndGradient ProjectionMatrix::lossAndGradient(const Map& map, double k,
                                                  const std::vector<double>& target,
                                                  const std::vector<double>& weights) const {
    const std::size_t n = std::size_t(pixels());
    DD_CHECK(map.size() == m_cells && target.size() == n && weights.size() == n);
    const int height = int(n) / m_width;
    const int blocks = std::min(height, k_maxRowBlocks);
    std::vector<std::vector<double>> acc(std::size_t(blocks), std::vector<double>(map.size(), 0.0));
    std::vector<double> blockLoss(std::size_t(blocks), 0.0), blockWeight(std::size_t(blocks), 0.0),
        blockK(std::size_t(blocks), 0.0);
    LossAndGradient out;
    out.rendered.assign(n, 0.0);
    tbb::parallel_for(0, blocks, [&](int bi) {
        const std::size_t i0 = std::size_t(height * bi / blocks) * std::size_t(m_width),
                          i1 = std::size_t(height * (bi + 1) / blocks) * std::size_t(m_width);
        auto& g = acc[std::size_t(bi)];
        for (std::size_t i = i0; i < i1; ++i) {
            double L = 0.0;
            for (std::size_t j = m_row[i]; j < m_row[i + 1]; ++j)
                L += double(m_weight[j]) * map.values[m_cell[j]];
            out.rendered[i] = k * L;
            const double w = weights[i];
            if (w == 0.0) continue;
            const double r = k * L - target[i];
            blockLoss[std::size_t(bi)] += w * r * r;
            blockWeight[std::size_t(bi)] += w;
            blockK[std::size_t(bi)] += w * r * L;
            const double lambda = w * r * k;
            if (lambda != 0.0)
                for (std::size_t j = m_row[i]; j < m_row[i + 1]; ++j)
                    g[m_cell[j]] += lambda * double(m_weight[j]);
        }
    });
    out.scalars.emissionScale = k;
    out.gradient.gas.assign(map.size(), 0.0);
    out.gradient.dust.assign(map.size(), 0.0);
    for (int bi = 0; bi < blocks; ++bi) {
        for (std::size_t c = 0; c < map.size(); ++c) out.gradient.gas[c] += acc[std::size_t(bi)][c];
        out.sumSquared += blockLoss[std::size_t(bi)];
        out.weightSum += blockWeight[std::size_t(bi)];
        out.gradient.emissionScale += blockK[std::size_t(bi)];
    }
    out.loss = 0.5 * out.sumSquared;
    return out;
}

StarDepthOperator::StarDepthOperator(int nr, int nz, double radius, double halfHeight,
                                     double stepCells)
    : m_nr(nr), m_nz(nz), m_radius(radius), m_halfHeight(halfHeight) {
    DD_CHECK(nr > 0 && nz > 0 && radius > 0.0 && halfHeight > 0.0);
    const std::size_t n = std::size_t(nr) * std::size_t(nz);
    DD_CHECK(n < (std::size_t(1) << 32));
    // Rows in parallel, each summed into a dense scratch row and kept as its touched cells.
    std::vector<std::vector<std::pair<std::uint32_t, double>>> perRow(n);
    tbb::parallel_for(0, nz, [&](int iz) {
        std::vector<double> dense(n, 0.0);
        std::vector<std::uint32_t> touched;
        for (int ir = 0; ir < nr; ++ir) {
            forEachRadialSample(nr, nz, radius, halfHeight, stepCells, ir, iz,
                                [&](const Bilinear& b, double ds) {
                                    for (int c = 0; c < 4; ++c) {
                                        if (b.weight[c] == 0.0) continue;
                                        if (dense[b.index[c]] == 0.0)
                                            touched.push_back(std::uint32_t(b.index[c]));
                                        dense[b.index[c]] += b.weight[c] * ds;
                                    }
                                });
            std::sort(touched.begin(), touched.end());
            auto& row = perRow[std::size_t(ir) + std::size_t(nr) * std::size_t(iz)];
            for (std::uint32_t c : touched) {
                row.push_back({c, dense[c]});
                dense[c] = 0.0;
            }
            touched.clear();
        }
    });
    m_row.assign(n + 1, 0);
    for (std::size_t c = 0; c < n; ++c) m_row[c + 1] = m_row[c] + perRow[c].size();
    m_cell.reserve(m_row[n]);
    m_weight.reserve(m_row[n]);
    for (const auto& row : perRow)
        for (const auto& [c, w] : row) {
            m_cell.push_back(c);
            m_weight.push_back(w);
        }
}

bool StarDepthOperator::fits(const Map& m) const {
    return m.nr == m_nr && m.nz == m_nz && m.radius == m_radius && m.halfHeight == m_halfHeight;
}

std::vector<double> StarDepthOperator::apply(const std::vector<double>& dust) const {
    const std::size_t n = m_row.size() - 1;
    DD_CHECK(dust.size() == n);
    std::vector<double> tau(n, 0.0);
    for (std::size_t c = 0; c < n; ++c) {
        double t = 0.0;
        for (std::size_t k = m_row[c]; k < m_row[c + 1]; ++k) t += m_weight[k] * dust[m_cell[k]];
        tau[c] = t;
    }
    return tau;
}

void StarDepthOperator::adjoint(const std::vector<double>& gDepth,
                                std::vector<double>& gDust) const {
    const std::size_t n = m_row.size() - 1;
    for (std::size_t c = 0; c < n; ++c) {
        const double gt = gDepth[c];
        if (gt == 0.0) continue;
        for (std::size_t k = m_row[c]; k < m_row[c + 1]; ++k) gDust[m_cell[k]] += m_weight[k] * gt;
    }
}

Map starDepth(const Map& dust, double stepCells) {
    Map out(dust.nr, dust.nz, dust.radius, dust.halfHeight);
    tbb::parallel_for(0, dust.nz, [&](int iz) {
        for (int ir = 0; ir < dust.nr; ++ir) {
            double tau = 0.0;
            forEachRadialSample(dust.nr, dust.nz, dust.radius, dust.halfHeight, stepCells, ir, iz,
                                [&](const Bilinear& b, double ds) { tau += dot(b, dust.values) * ds; });
            out.at(ir, iz) = tau;
        }
    });
    return out;
}

std::vector<double> renderImage(const Nebula& nebula, const ImageGeometry& geometry,
                                ModelTerms terms, const MarchOptions& options) {
    return renderImage(nebula, RayPlan(nebula, geometry, options), terms);
}

std::vector<double> renderImage(const Nebula& nebula, const RayPlan& plan, ModelTerms terms,
                                const StarDepthOperator* depth) {
    checkInputs(nebula, plan, terms);
    const MarchInputs m(nebula, plan, terms, depth);
    std::vector<double> img(std::size_t(plan.pixels()), 0.0);
    const ModelScalars& k = nebula.scalars;
    tbb::parallel_for(0, plan.pixels(), [&](int i) {
        const RadianceParts L = marchForward(m, i);
        img[std::size_t(i)] = k.emissionScale * L.emission + k.starLuminosity * L.scattered;
    });
    return img;
}

LossAndGradient lossAndGradient(const Nebula& nebula, const ImageGeometry& geometry,
                                ModelTerms terms, const std::vector<double>& target,
                                const std::vector<double>& weights, const MarchOptions& options) {
    return lossAndGradient(nebula, RayPlan(nebula, geometry, options), terms, target, weights);
}

LossAndGradient lossAndGradient(const Nebula& nebula, const RayPlan& plan, ModelTerms terms,
                                const std::vector<double>& target,
                                const std::vector<double>& weights,
                                const StarDepthOperator* depth, LinearScalars solve) {
    checkInputs(nebula, plan, terms);
    const ImageGeometry& geometry = plan.geometry();
    const std::size_t pixels = std::size_t(plan.pixels());
    DD_CHECK(target.size() == pixels && weights.size() == pixels);
    MarchInputs m(nebula, plan, terms, depth);
    if ((solve.emissionScale || solve.starLuminosity) && terms == ModelTerms::Full) {
        // Variable projection (Golub & Pereyra 1973): the image is linear in k_e and Φ, so a
        // first pass renders its two parts and the scalars are solved exactly; the gradient
        // with respect to the maps at that solution is the gradient of the loss minimized over
        // them (the envelope theorem).
        std::vector<RadianceParts> parts(pixels);
        tbb::parallel_for(0, plan.pixels(),
                          [&](int i) { parts[std::size_t(i)] = marchForward(m, i); });
        solveLinearScalars(parts, target, weights, solve, m.scalars);
    }
    const std::size_t cells = nebula.gas.size();
    const int blocks = std::min(geometry.height, k_maxRowBlocks);
    std::vector<GradientAccumulator> acc(static_cast<std::size_t>(blocks),
                                         GradientAccumulator{cells});
    std::vector<double> blockLoss(std::size_t(blocks), 0.0), blockWeight(std::size_t(blocks), 0.0);
    LossAndGradient out;
    out.rendered.assign(pixels, 0.0);
    tbb::parallel_for(0, blocks, [&](int bi) {
        const int y0 = geometry.height * bi / blocks, y1 = geometry.height * (bi + 1) / blocks;
        GradientAccumulator& g = acc[std::size_t(bi)];
        std::vector<StoredSample> samples;
        for (int i = y0 * geometry.width; i < y1 * geometry.width; ++i) {
            const double L = marchForwardStored(m, i, samples);
            out.rendered[std::size_t(i)] = L;
            const double w = weights[std::size_t(i)];
            if (w == 0.0) continue;
            const double r = L - target[std::size_t(i)];
            blockLoss[std::size_t(bi)] += w * r * r;
            blockWeight[std::size_t(bi)] += w;
            if (!samples.empty() && r != 0.0) marchBackward(m, i, samples, L, w * r, g);
        }
    });
    Gradient& grad = out.gradient;
    grad.gas.assign(cells, 0.0);
    grad.dust.assign(cells, 0.0);
    std::vector<double> gAttenuation(cells, 0.0);
    for (int bi = 0; bi < blocks; ++bi) {
        const GradientAccumulator& g = acc[std::size_t(bi)];
        for (std::size_t j = 0; j < cells; ++j) {
            grad.gas[j] += g.gas[j];
            grad.dust[j] += g.dust[j];
            gAttenuation[j] += g.attenuation[j];
        }
        grad.emissionScale += g.emissionScale;
        grad.dustScale += g.dustScale;
        grad.starLuminosity += g.starLuminosity;
        out.sumSquared += blockLoss[std::size_t(bi)];
        out.weightSum += blockWeight[std::size_t(bi)];
    }
    out.loss = 0.5 * out.sumSquared;
    out.scalars = m.scalars;
    if (terms == ModelTerms::Full) {
        // E_c = exp(-k_d τ*_c / a) at the cells, τ* = starDepth(dust): the attenuation's
        // gradient lands on k_d and, through τ*, on the dust map.
        const double a = nebula.optics.albedo, kd = m.scalars.dustScale;
        std::vector<double> gDepth(cells, 0.0);
        for (std::size_t c = 0; c < cells; ++c) {
            const double gE = gAttenuation[c] * m.attenuation[c];
            gDepth[c] = -gE * kd / a;
            grad.dustScale -= gE * m.depth[c] / a;
        }
        if (depth)
            depth->adjoint(gDepth, grad.dust);
        else
            starDepthAdjoint(nebula.dust, plan.stepCells(), gDepth, grad.dust);
    }
    return out;
}

}  // namespace dustdome::reconstruct
