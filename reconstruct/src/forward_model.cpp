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

void scatter(const Bilinear& b, double g, std::vector<double>& out) {
    for (int c = 0; c < 4; ++c) out[b.index[c]] += g * b.weight[c];
}

// The radial segment from the star to a cell centre, by the midpoint rule (paper 001 Fig. 10).
int radialSteps(const Map& m, double rc, double zc, double stepCells) {
    const double h = stepCells * std::min(m.cellR(), m.cellZ());
    return std::max(1, static_cast<int>(std::ceil(std::hypot(rc, zc) / h)));
}

// The transpose of starDepth(): d(loss)/d(dust) from d(loss)/d(τ*) at the cell centres.
void starDepthAdjoint(const Map& dust, double stepCells, const std::vector<double>& gDepth,
                      std::vector<double>& gDust) {
    for (int iz = 0; iz < dust.nz; ++iz)
        for (int ir = 0; ir < dust.nr; ++ir) {
            const double gt = gDepth[std::size_t(ir) + std::size_t(dust.nr) * std::size_t(iz)];
            if (gt == 0.0) continue;
            const double rc = (ir + 0.5) * dust.cellR();
            const double zc = -dust.halfHeight + (iz + 0.5) * dust.cellZ();
            const int n = radialSteps(dust, rc, zc, stepCells);
            const double ds = std::hypot(rc, zc) / n;
            Bilinear b;
            for (int k = 0; k < n; ++k) {
                const double t = (k + 0.5) / n;
                if (bilinear(dust, t * rc, t * zc, b)) scatter(b, gt * ds, gDust);
            }
        }
}

struct PixelRay {
    double X, Y, half;  // image-plane point and the half chord through the bounding sphere
    int steps;
    double ds;
};

struct RayContext {
    const Nebula& nebula;
    const ImageGeometry& geometry;
    ModelTerms terms;
    MarchOptions options;
    glm::dvec3 axis;
    double boundingRadius;
    double step;  // target step length
    double minRho2;
    optics::HenyeyGreenstein phase;
    std::vector<double> depth;  // τ* at the dust map's cell centres (Full only)

    RayContext(const Nebula& n, const ImageGeometry& g, ModelTerms t, const MarchOptions& o)
        : nebula(n), geometry(g), terms(t), options(o), phase(n.optics.g) {
        volumes::AxisymmetricPlacement placement;
        placement.inclinationDeg = g.inclinationDeg;
        placement.orientationDeg = g.orientationDeg;
        axis = placement.axis();
        const Map& m = n.gas;
        boundingRadius = std::hypot(m.radius, m.halfHeight);
        const double cell = std::min(m.cellR(), m.cellZ());
        step = o.stepCells * cell;
        minRho2 = std::pow(o.minStarDistanceCells * cell, 2);
        if (t == ModelTerms::Full) depth = starDepth(n.dust, o.stepCells).values;
    }

    bool ray(int x, int y, PixelRay& p) const {
        p.X = (x + 0.5 - geometry.centerX) * geometry.pixelSize;
        p.Y = -(y + 0.5 - geometry.centerY) * geometry.pixelSize;
        const double b2 = boundingRadius * boundingRadius - p.X * p.X - p.Y * p.Y;
        if (!(b2 > 0.0)) return false;
        p.half = std::sqrt(b2);
        p.steps = std::max(1, static_cast<int>(std::ceil(2.0 * p.half / step)));
        p.ds = 2.0 * p.half / p.steps;
        return true;
    }
};

// What one ray sample needs, forward and backward.
struct SampleTerms {
    bool inside = false;
    Bilinear b;
    double gas = 0.0, dust = 0.0, depth = 0.0;
    double phaseFlux = 0.0;  // p(μ)/(2π) · 1/(4π ρ²)
};

SampleTerms sampleAt(const RayContext& c, const PixelRay& p, int k) {
    SampleTerms s;
    const glm::dvec3 x(p.X, p.Y, p.half - (k + 0.5) * p.ds);
    const double hz = glm::dot(x, c.axis);
    const double rho2 = glm::dot(x, x);
    const double r = std::sqrt(std::max(0.0, rho2 - hz * hz));
    if (!bilinear(c.nebula.gas, r, hz, s.b)) return s;
    s.inside = true;
    s.gas = dot(s.b, c.nebula.gas.values);
    if (c.terms == ModelTerms::Full) {
        s.dust = dot(s.b, c.nebula.dust.values);
        s.depth = dot(s.b, c.depth);
        const double rho = std::sqrt(rho2);
        const double mu = rho > 0.0 ? x.z / rho : 0.0;  // star → x against x → camera (+Z)
        // DESIGN.md "Table normalization": thin-voxel scattering τ p(μ)/(2π); flux Φ/(4πρ²).
        s.phaseFlux = c.phase.pdf(mu) / (2.0 * std::numbers::pi) /
                      (4.0 * std::numbers::pi * std::max(rho2, c.minRho2));
    }
    return s;
}

double marchForward(const RayContext& c, const PixelRay& p) {
    const ModelScalars& k = c.nebula.scalars;
    const double a = c.nebula.optics.albedo;
    double L = 0.0, C = 0.0;
    for (int i = 0; i < p.steps; ++i) {
        const SampleTerms s = sampleAt(c, p, i);
        if (!s.inside) continue;
        if (c.terms == ModelTerms::EmissionOnly) {
            L += k.emissionScale * s.gas * p.ds;  // paper 001 eq. 4 / 5
            continue;
        }
        // Paper 001 eq. 1 and 2 by the midpoint rule: T at the step's centre.
        const double kappa = k.dustScale * s.dust / a;
        const double E = std::exp(-k.dustScale * s.depth / a);
        const double q =
            k.emissionScale * s.gas + k.dustScale * s.dust * s.phaseFlux * k.starLuminosity * E;
        L += std::exp(-(C + 0.5 * kappa * p.ds)) * q * p.ds;
        C += kappa * p.ds;
    }
    return L;
}

struct GradientAccumulator {
    std::vector<double> gas, dust, depth;
    double emissionScale = 0.0, dustScale = 0.0, starLuminosity = 0.0;
    explicit GradientAccumulator(std::size_t n) : gas(n, 0.0), dust(n, 0.0), depth(n, 0.0) {}
};

// One ray sample as the forward pass leaves it for the backward pass.
struct StoredSample {
    SampleTerms s;
    double T = 0.0, E = 0.0, scattered = 0.0, contribution = 0.0;
};

// The forward pass of marchForward, keeping every sample for the adjoint.
double marchForwardStored(const RayContext& c, const PixelRay& p, std::vector<StoredSample>& out) {
    out.clear();
    const ModelScalars& k = c.nebula.scalars;
    const double a = c.nebula.optics.albedo;
    double L = 0.0, C = 0.0;
    for (int i = 0; i < p.steps; ++i) {
        StoredSample st;
        st.s = sampleAt(c, p, i);
        if (!st.s.inside) continue;
        if (c.terms == ModelTerms::EmissionOnly) {
            st.contribution = k.emissionScale * st.s.gas * p.ds;
        } else {
            const double kappa = k.dustScale * st.s.dust / a;
            st.E = std::exp(-k.dustScale * st.s.depth / a);
            st.scattered = k.dustScale * st.s.dust * st.s.phaseFlux * k.starLuminosity * st.E;
            st.T = std::exp(-(C + 0.5 * kappa * p.ds));
            st.contribution = st.T * (k.emissionScale * st.s.gas + st.scattered) * p.ds;
            C += kappa * p.ds;
        }
        L += st.contribution;
        out.push_back(st);
    }
    return L;
}

// The adjoint of marchForward for one pixel from its stored samples, given its radiance L and
// λ = ∂E/∂L.
void marchBackward(const RayContext& c, const PixelRay& p, const std::vector<StoredSample>& samples,
                   double L, double lambda, GradientAccumulator& g) {
    const ModelScalars& k = c.nebula.scalars;
    const double a = c.nebula.optics.albedo;
    double before = 0.0;
    for (const StoredSample& st : samples) {
        const SampleTerms& s = st.s;
        if (c.terms == ModelTerms::EmissionOnly) {
            const double gq = lambda * p.ds;
            scatter(s.b, gq * k.emissionScale, g.gas);
            g.emissionScale += gq * s.gas;
            continue;
        }
        const double E = st.E, scattered = st.scattered, T = st.T, contribution = st.contribution;
        // κ_i dims its own sample by half a step and every later sample by a whole step.
        const double after = L - before - contribution;
        const double gKappa = -lambda * p.ds * (after + 0.5 * contribution);
        const double gq = lambda * T * p.ds;

        scatter(s.b, gq * k.emissionScale, g.gas);
        g.emissionScale += gq * s.gas;
        const double gDust =
            gq * k.dustScale * s.phaseFlux * k.starLuminosity * E + gKappa * k.dustScale / a;
        scatter(s.b, gDust, g.dust);
        scatter(s.b, -gq * scattered * k.dustScale / a, g.depth);
        g.starLuminosity += gq * k.dustScale * s.dust * s.phaseFlux * E;
        g.dustScale +=
            gq * (s.dust * s.phaseFlux * k.starLuminosity * E - scattered * s.depth / a) +
            gKappa * s.dust / a;
        before += contribution;
    }
}

void checkInputs(const Nebula& n, const ImageGeometry& g, ModelTerms terms) {
    DD_CHECK(g.width > 0 && g.height > 0 && g.pixelSize > 0.0);
    DD_CHECK(n.gas.nr > 0 && n.gas.nz > 0 && n.gas.size() == std::size_t(n.gas.nr) * n.gas.nz);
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

Map starDepth(const Map& dust, double stepCells) {
    Map out(dust.nr, dust.nz, dust.radius, dust.halfHeight);
    tbb::parallel_for(0, dust.nz, [&](int iz) {
        for (int ir = 0; ir < dust.nr; ++ir) {
            const double rc = (ir + 0.5) * dust.cellR();
            const double zc = -dust.halfHeight + (iz + 0.5) * dust.cellZ();
            const int n = radialSteps(dust, rc, zc, stepCells);
            const double ds = std::hypot(rc, zc) / n;
            double tau = 0.0;
            Bilinear b;
            for (int k = 0; k < n; ++k) {
                const double t = (k + 0.5) / n;
                if (bilinear(dust, t * rc, t * zc, b)) tau += dot(b, dust.values) * ds;
            }
            out.at(ir, iz) = tau;
        }
    });
    return out;
}

std::vector<double> renderImage(const Nebula& nebula, const ImageGeometry& geometry,
                                ModelTerms terms, const MarchOptions& options) {
    checkInputs(nebula, geometry, terms);
    const RayContext c(nebula, geometry, terms, options);
    std::vector<double> img(std::size_t(geometry.width) * std::size_t(geometry.height), 0.0);
    tbb::parallel_for(0, geometry.height, [&](int y) {
        for (int x = 0; x < geometry.width; ++x) {
            PixelRay p;
            if (c.ray(x, y, p))
                img[std::size_t(y) * std::size_t(geometry.width) + std::size_t(x)] =
                    marchForward(c, p);
        }
    });
    return img;
}

LossAndGradient lossAndGradient(const Nebula& nebula, const ImageGeometry& geometry,
                                ModelTerms terms, const std::vector<double>& target,
                                const std::vector<double>& weights, const MarchOptions& options) {
    checkInputs(nebula, geometry, terms);
    const std::size_t pixels = std::size_t(geometry.width) * std::size_t(geometry.height);
    DD_CHECK(target.size() == pixels && weights.size() == pixels);
    const RayContext c(nebula, geometry, terms, options);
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
        for (int y = y0; y < y1; ++y)
            for (int x = 0; x < geometry.width; ++x) {
                const std::size_t i = std::size_t(y) * std::size_t(geometry.width) + std::size_t(x);
                PixelRay p;
                const bool hit = c.ray(x, y, p);
                const double L = hit ? marchForwardStored(c, p, samples) : 0.0;
                out.rendered[i] = L;
                const double w = weights[i];
                if (w == 0.0) continue;
                const double r = L - target[i];
                blockLoss[std::size_t(bi)] += w * r * r;
                blockWeight[std::size_t(bi)] += w;
                if (hit && r != 0.0) marchBackward(c, p, samples, L, w * r, g);
            }
    });
    Gradient& grad = out.gradient;
    grad.gas.assign(cells, 0.0);
    grad.dust.assign(cells, 0.0);
    std::vector<double> gDepth(cells, 0.0);
    for (int bi = 0; bi < blocks; ++bi) {
        const GradientAccumulator& g = acc[std::size_t(bi)];
        for (std::size_t j = 0; j < cells; ++j) {
            grad.gas[j] += g.gas[j];
            grad.dust[j] += g.dust[j];
            gDepth[j] += g.depth[j];
        }
        grad.emissionScale += g.emissionScale;
        grad.dustScale += g.dustScale;
        grad.starLuminosity += g.starLuminosity;
        out.sumSquared += blockLoss[std::size_t(bi)];
        out.weightSum += blockWeight[std::size_t(bi)];
    }
    out.loss = 0.5 * out.sumSquared;
    if (terms == ModelTerms::Full) {
        // τ* = starDepth(dust) enters through k_d τ*/a; its adjoint lands on the dust map.
        starDepthAdjoint(nebula.dust, options.stepCells, gDepth, grad.dust);
    }
    return out;
}

}  // namespace dustdome::reconstruct
