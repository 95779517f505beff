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
    if (!(r.noiseAmplitude >= 0.0)) badParameter("noiseAmplitude", ">= 0", r.noiseAmplitude);
    if (!(r.noiseFrequency >= 0.0) || !std::isfinite(r.noiseFrequency))
        badParameter("noiseFrequency", ">= 0 and finite", r.noiseFrequency);
    if (r.noiseOctaves < 0 || r.noiseOctaves > 16)
        badParameter("noiseOctaves", "in 0..16", r.noiseOctaves);
    if (!(r.noisePersistence >= 0.0) || !std::isfinite(r.noisePersistence))
        badParameter("noisePersistence", ">= 0 and finite", r.noisePersistence);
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

NebulaDensity::NebulaDensity(const scene::DustGeneratorRecipe& recipe, const Box& box)
    : m_recipe(recipe), m_box(box), m_noise(recipe.seed) {
    validateRecipe(recipe);
    box.validate("generator");
    // The recipe's positions are box coordinates in [-1, 1] per axis (generator_recipe.h).
    m_center = box.center() + recipe.center * 0.5 * box.size;
    m_halfExtent = 0.5 * std::max({box.size.x, box.size.y, box.size.z});
    m_cloudDir = glm::normalize(recipe.cloudDirection);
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
    return (1.0 - cloud) * nebula + cloud * r.cloudDensity;
}

double NebulaDensity::operator()(const glm::dvec3& world) const {
    const double base = smooth(world);
    const auto& r = m_recipe;
    if (r.noiseAmplitude == 0.0 || r.noiseOctaves == 0) return base;
    // Section 4.3: 3D Perlin noise modulates the scattering depth, density *= max(0, 1 + amp *
    // noise) (generator_recipe.h); noiseFrequency cycles across the box's longest edge.
    const glm::dvec3 q = (world - m_box.origin) / (2.0 * m_halfExtent) * r.noiseFrequency;
    const double n = m_noise.fractal(q, r.noiseOctaves, r.noisePersistence);
    return base * std::max(0.0, 1.0 + r.noiseAmplitude * n);
}

void NebulaDensity::row(const glm::dvec3* world, int count, double* out) const {
    const auto& r = m_recipe;
    if (r.noiseAmplitude == 0.0 || r.noiseOctaves == 0 || count == 0) {
        for (int i = 0; i < count; ++i) out[i] = smooth(world[i]);
        return;
    }
    // As operator(), the noise coordinates q computed per point the same way.
    std::vector<double> xs(static_cast<std::size_t>(count));
    glm::dvec3 q0{};
    for (int i = 0; i < count; ++i) {
        const glm::dvec3 q = (world[i] - m_box.origin) / (2.0 * m_halfExtent) * r.noiseFrequency;
        DD_DCHECK(i == 0 || (q.y == q0.y && q.z == q0.z));
        if (i == 0) q0 = q;
        xs[static_cast<std::size_t>(i)] = q.x;
    }
    m_noise.fractalRow(xs.data(), count, q0.y, q0.z, r.noiseOctaves, r.noisePersistence, out);
    for (int i = 0; i < count; ++i)
        out[i] = smooth(world[i]) * std::max(0.0, 1.0 + r.noiseAmplitude * out[i]);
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
