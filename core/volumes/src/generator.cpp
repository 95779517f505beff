#include "dustdome/volumes/generator.h"

#include "dustdome/base/check.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <glm/geometric.hpp>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <vector>

namespace dustdome::volumes {
namespace {

[[noreturn]] void badParameter(const char* name, const char* rule, double value) {
    std::ostringstream s;
    s << "generator: " << name << " must be " << rule << " (got " << value << ")";
    throw Error(s.str());
}

// The quintic smoothstep of Perlin 2002 (C2), clamped: 0 for t <= 0, 1 for t >= 1.
double smoothRise(double t) {
    t = std::clamp(t, 0.0, 1.0);
    return t * t * t * (t * (t * 6.0 - 15.0) + 10.0);
}

}  // namespace

void validateRecipe(const scene::DustGeneratorRecipe& r) {
    if (r.resolution < 1) badParameter("resolution", ">= 1", r.resolution);
    for (int a = 0; a < 3; ++a)
        if (!std::isfinite(r.center[a])) badParameter("center", "finite", r.center[a]);
    if (!(r.bubbleRadius >= 0.0)) badParameter("bubbleRadius", ">= 0", r.bubbleRadius);
    if (!(r.bubbleDensity >= 0.0)) badParameter("bubbleDensity", ">= 0", r.bubbleDensity);
    if (!(r.shellThickness > 0.0)) badParameter("shellThickness", "> 0", r.shellThickness);
    if (!(r.falloffLength > 0.0)) badParameter("falloffLength", "> 0", r.falloffLength);
    const double dirLen = glm::length(r.cloudDirection);
    if (!(dirLen > 0.0) || !std::isfinite(dirLen))
        badParameter("cloudDirection", "a non-zero finite vector; its length is", dirLen);
    if (!std::isfinite(r.cloudDistance)) badParameter("cloudDistance", "finite", r.cloudDistance);
    if (!(r.cloudEdgeWidth >= 0.0)) badParameter("cloudEdgeWidth", ">= 0", r.cloudEdgeWidth);
    if (!(r.cloudDensity >= 0.0)) badParameter("cloudDensity", ">= 0", r.cloudDensity);
    if (!(r.noiseAmplitude >= 0.0) || !std::isfinite(r.noiseAmplitude))
        badParameter("noiseAmplitude", ">= 0 and finite", r.noiseAmplitude);
    if (!(r.noiseFrequency >= 0.0) || !std::isfinite(r.noiseFrequency))
        badParameter("noiseFrequency", ">= 0 and finite", r.noiseFrequency);
    if (r.noiseOctaves < 0 || r.noiseOctaves > 16)
        badParameter("noiseOctaves", "in 0..16", r.noiseOctaves);
    if (!(r.noisePersistence >= 0.0) || !std::isfinite(r.noisePersistence))
        badParameter("noisePersistence", ">= 0 and finite", r.noisePersistence);
    for (int a = 0; a < 3; ++a)
        if (!std::isfinite(r.globuleCenter[a]))
            badParameter("globuleCenter", "finite", r.globuleCenter[a]);
    if (!(r.globuleRadius > 0.0) || !std::isfinite(r.globuleRadius))
        badParameter("globuleRadius", "> 0 and finite", r.globuleRadius);
    if (!(r.globuleDensity >= 0.0) || !std::isfinite(r.globuleDensity))
        badParameter("globuleDensity", ">= 0 and finite", r.globuleDensity);
    if (!(r.noiseRidge >= 0.0 && r.noiseRidge <= 1.0))
        badParameter("noiseRidge", "in [0, 1]", r.noiseRidge);
    if (!(r.noiseWarp >= 0.0) || !std::isfinite(r.noiseWarp))
        badParameter("noiseWarp", ">= 0 and finite", r.noiseWarp);
    if (!(r.edgeFalloff >= 0.0 && r.edgeFalloff <= 1.0))
        badParameter("edgeFalloff", "in [0, 1]", r.edgeFalloff);
}

GridDims generatorDims(const scene::DustGeneratorRecipe& recipe, const Box& box) {
    validateRecipe(recipe);
    box.validate("generator");
    const double longest = std::max({box.size.x, box.size.y, box.size.z});
    auto count = [&](double s) {
        return std::max(1, static_cast<int>(std::lround(recipe.resolution * s / longest)));
    };
    return {count(box.size.x), count(box.size.y), count(box.size.z)};
}

namespace {

// Offsets that decorrelate the three components of the warp field from each other and from the
// density's own noise (any far-apart, non-lattice points do; the noise's period is 256).
constexpr glm::dvec3 k_warpOffset[3] = {
    {31.416, 47.853, 12.275}, {-71.3, 19.61, 88.09}, {103.7, -57.21, -33.39}};

// The noise's normalization is measured on a lattice of k_normSamples^3 points at the centres of
// equal cells of the box (NebulaDensity's constructor).
constexpr int k_normSamples = 24;

}  // namespace

NebulaDensity::NebulaDensity(const scene::DustGeneratorRecipe& recipe, const Box& box)
    : m_recipe(recipe), m_box(box), m_noise(recipe.seed) {
    validateRecipe(recipe);
    box.validate("generator");
    // The recipe's positions are box coordinates in [-1, 1] per axis (generator_recipe.h).
    m_center = box.center() + recipe.center * 0.5 * box.size;
    m_globuleCenter = box.center() + recipe.globuleCenter * 0.5 * box.size;
    m_halfExtent = 0.5 * std::max({box.size.x, box.size.y, box.size.z});
    m_cloudDir = glm::normalize(recipe.cloudDirection);
    // The noise's contrast is documented as the standard deviation of ln(density)
    // (generator_recipe.h), so the raw fractal is normalized to zero mean and unit RMS over this
    // box, measured on a lattice of cell centres: whatever the octaves, persistence, ridge and
    // warp, noiseAmplitude then means the same contrast. The lattice and the voxels sample one
    // realization of the field, so they differ only by the lattice's sampling error.
    if (recipe.noiseAmplitude > 0.0 && recipe.noiseOctaves > 0) {
        const int n = k_normSamples;
        double sum = 0.0, sum2 = 0.0;
        for (int k = 0; k < n; ++k)
            for (int j = 0; j < n; ++j)
                for (int i = 0; i < n; ++i) {
                    const glm::dvec3 f{(i + 0.5) / n, (j + 0.5) / n, (k + 0.5) / n};
                    const double v = rawNoise(noiseCoordinates(box.origin + f * box.size));
                    sum += v;
                    sum2 += v * v;
                }
        const double count = double(n) * n * n;
        m_noiseMean = sum / count;
        const double variance = std::max(0.0, sum2 / count - m_noiseMean * m_noiseMean);
        // A field without variance (frequency 0) has nothing to normalize: no noise.
        m_noiseOn = variance > 1e-24;
        m_noiseInvRms = m_noiseOn ? 1.0 / std::sqrt(variance) : 0.0;
    }
}

glm::dvec3 NebulaDensity::noiseCoordinates(const glm::dvec3& world) const {
    // noiseFrequency cycles across the box's longest edge.
    return (world - m_box.origin) / (2.0 * m_halfExtent) * m_recipe.noiseFrequency;
}

double NebulaDensity::rawNoise(const glm::dvec3& q) const {
    const auto& r = m_recipe;
    glm::dvec3 w{0.0};
    if (r.noiseWarp > 0.0)
        for (int a = 0; a < 3; ++a) w[a] = m_noise.fractal(q + k_warpOffset[a], 2, 0.5);
    return warpedNoise(q, w);
}

double NebulaDensity::warpedNoise(const glm::dvec3& q, const glm::dvec3& w) const {
    const auto& r = m_recipe;
    // Domain warping (Musgrave's distorted noise, Ebert et al. 2003 ch. 16; I. Quilez, "Domain
    // warping", 2002): the point moves by w, a vector field of 2-octave fBm read at q plus
    // k_warpOffset, which stretches and folds the features into wisps and curls as shear does.
    const glm::dvec3 p = r.noiseWarp > 0.0 ? q + r.noiseWarp * w : q;
    if (r.noiseRidge == 0.0) return m_noise.fractal(p, r.noiseOctaves, r.noisePersistence);
    const PerlinNoise::Octaves o = m_noise.fractalAndRidged(p, r.noiseOctaves, r.noisePersistence);
    return (1.0 - r.noiseRidge) * o.fbm + r.noiseRidge * o.ridged;
}

double NebulaDensity::lognormal(double raw) const {
    // ln(density / smooth) = amp * n - amp^2 / 2 with n of zero mean and unit RMS: the density of
    // isothermal supersonic turbulence is lognormal with the mean of ln(rho/rho0) at -sigma^2/2
    // (Vazquez-Semadeni 1994, ApJ 423, 681; Padoan, Nordlund & Jones 1997, MNRAS 288, 145),
    // which keeps the mean density, and so the dust's mass, at the smooth profile's for Gaussian n.
    const double a = m_recipe.noiseAmplitude;
    const double n = (raw - m_noiseMean) * m_noiseInvRms;
    return std::exp(a * n - 0.5 * a * a);
}

double NebulaDensity::edge(const glm::dvec3& world) const {
    const double w = m_recipe.edgeFalloff * m_halfExtent;
    if (w == 0.0) return 1.0;
    // A C2 ramp (the quintic smoothstep) from 0 on each face to 1 at edgeFalloff inside it, per
    // axis, so that the dust ends without a visible straight edge (issue 22).
    double e = 1.0;
    for (int a = 0; a < 3; ++a) {
        const double inside =
            std::min(world[a] - m_box.origin[a], m_box.origin[a] + m_box.size[a] - world[a]);
        e *= smoothRise(inside / w);
    }
    return e;
}

double NebulaDensity::smooth(const glm::dvec3& world) const {
    const auto& r = m_recipe;
    const glm::dvec3 d = (world - m_center) / m_halfExtent;
    const double dist = glm::length(d);
    // Paper 000 section 4.3: the star sits in a bubble of low density swept clean by its wind;
    // the swept-up dust piles up at the bubble's edge, where density rises sharply (over
    // shellThickness, to the peak 1.0); beyond the shell it falls off exponentially.
    const double shellOuter = r.bubbleRadius + r.shellThickness;
    double nebula;
    if (dist < shellOuter)
        nebula = r.bubbleDensity +
                 (1.0 - r.bubbleDensity) * smoothRise((dist - r.bubbleRadius) / r.shellThickness);
    else
        nebula = std::exp(-(dist - shellOuter) / r.falloffLength);
    // The far side is filled by the dense interstellar cloud in which the star formed (section
    // 4.3): a soft front, half-way at cloudDistance along cloudDirection.
    const double along = glm::dot(d, m_cloudDir);
    const double cloud = r.cloudEdgeWidth > 0.0
                             ? smoothRise((along - r.cloudDistance) / r.cloudEdgeWidth + 0.5)
                             : (along >= r.cloudDistance ? 1.0 : 0.0);
    double density = (1.0 - cloud) * nebula + cloud * r.cloudDensity;
    if (r.globuleDensity > 0.0) {
        // A globule: a flat dense core with a steep edge, as Bok globules' Bonnor-Ebert profiles
        // (Alves, Lada & Lada 2001, Nature 409, 159: B68), here 1 - smoothstep, C2 and 0 beyond
        // globuleRadius; the noise roughens its edge.
        const double rg = glm::length(world - m_globuleCenter) / m_halfExtent / r.globuleRadius;
        density += r.globuleDensity * (1.0 - smoothRise(rg));
    }
    return edge(world) * density;
}

double NebulaDensity::operator()(const glm::dvec3& world) const {
    const double base = smooth(world);
    if (!m_noiseOn) return base;
    return base * lognormal(rawNoise(noiseCoordinates(world)));
}

void NebulaDensity::row(const glm::dvec3* world, int count, double* out) const {
    const auto& r = m_recipe;
    if (!m_noiseOn || count == 0) {
        for (int i = 0; i < count; ++i) out[i] = smooth(world[i]);
        return;
    }
    // As operator(), the noise coordinates q computed per point the same way.
    std::vector<double> xs(static_cast<std::size_t>(count));
    glm::dvec3 q0{};
    for (int i = 0; i < count; ++i) {
        const glm::dvec3 q = noiseCoordinates(world[i]);
        DD_DCHECK(i == 0 || (q.y == q0.y && q.z == q0.z));
        if (i == 0) q0 = q;
        xs[static_cast<std::size_t>(i)] = q.x;
    }
    if (r.noiseWarp == 0.0 && r.noiseRidge == 0.0) {
        m_noise.fractalRow(xs.data(), count, q0.y, q0.z, r.noiseOctaves, r.noisePersistence, out);
        for (int i = 0; i < count; ++i) out[i] = smooth(world[i]) * lognormal(out[i]);
        return;
    }
    // The warp field is read at the unwarped points, a row, so it shares the lattice cells'
    // hashes (fractalRow, bit for bit fractal()); the warped points are not a row.
    std::vector<double> w[3];
    if (r.noiseWarp > 0.0) {
        std::vector<double> shifted(xs.size());
        for (int a = 0; a < 3; ++a) {
            const glm::dvec3& off = k_warpOffset[a];
            for (std::size_t i = 0; i < xs.size(); ++i) shifted[i] = xs[i] + off.x;
            w[a].resize(xs.size());
            m_noise.fractalRow(shifted.data(), count, q0.y + off.y, q0.z + off.z, 2, 0.5,
                               w[a].data());
        }
    }
    for (int i = 0; i < count; ++i) {
        const std::size_t k = static_cast<std::size_t>(i);
        const glm::dvec3 q{xs[k], q0.y, q0.z};
        const glm::dvec3 wi =
            r.noiseWarp > 0.0 ? glm::dvec3{w[0][k], w[1][k], w[2][k]} : glm::dvec3{0.0};
        out[i] = smooth(world[i]) * lognormal(warpedNoise(q, wi));
    }
}

DustGrid generateNebula(const scene::DustGeneratorRecipe& recipe, const Box& box,
                        double depthPerParsec, const MemoryBudget& budget) {
    if (!(depthPerParsec >= 0.0) || !std::isfinite(depthPerParsec))
        badParameter("depth per parsec", ">= 0 and finite", depthPerParsec);
    const NebulaDensity field(recipe, box);
    DustGrid grid(generatorDims(recipe, box), box, budget, "density");
    const GridDims n = grid.dims();
    tbb::parallel_for(tbb::blocked_range<int>(0, n.nz), [&](const tbb::blocked_range<int>& ks) {
        std::vector<glm::dvec3> points(static_cast<std::size_t>(n.nx));
        std::vector<double> values(static_cast<std::size_t>(n.nx));
        for (int k = ks.begin(); k != ks.end(); ++k)
            for (int j = 0; j < n.ny; ++j) {
                for (int i = 0; i < n.nx; ++i)
                    points[static_cast<std::size_t>(i)] = grid.voxelCenter(i, j, k);
                field.row(points.data(), n.nx, values.data());
                for (int i = 0; i < n.nx; ++i)
                    grid.at(i, j, k) =
                        static_cast<float>(depthPerParsec * values[static_cast<std::size_t>(i)]);
            }
    });
    return grid;
}

}  // namespace dustdome::volumes
