// Per-star illumination depths (issue 5 item 7): the O(N^3) sweep against exact depths and the
// brute-force ray march, for stars inside and outside the box, at a voxel centre and on a corner.
#include "dustdome/volumes/illumination.h"
#include "dustdome/volumes/generator.h"
#include "dustdome/volumes/pyramid.h"

#include <gtest/gtest.h>

#include <glm/common.hpp>
#include <glm/geometric.hpp>

#include <algorithm>
#include <cmath>
#include <functional>

namespace dustdome::volumes {
namespace {

const MemoryBudget k_budget(std::uint64_t{4} << 30);

// sigma exactly representable in float, so that the grid holds exactly the sigma of the exact
// depths below.
DustGrid uniform(GridDims n, Box box, double sigma) {
    DustGrid g(n, box, k_budget);
    std::fill(g.values().begin(), g.values().end(), static_cast<float>(sigma));
    return g;
}

// The length of the segment a-b inside the box (slab clipping): for uniform dust sigma the exact
// depth is sigma times this.
double lengthInside(const Box& box, const glm::dvec3& a, const glm::dvec3& b) {
    double t0 = 0.0, t1 = 1.0;
    const glm::dvec3 d = b - a;
    for (int k = 0; k < 3; ++k) {
        if (d[k] == 0.0) {
            if (a[k] < box.origin[k] || a[k] > box.max()[k]) return 0.0;
            continue;
        }
        double lo = (box.origin[k] - a[k]) / d[k], hi = (box.max()[k] - a[k]) / d[k];
        if (lo > hi) std::swap(lo, hi);
        t0 = std::max(t0, lo);
        t1 = std::min(t1, hi);
    }
    return t1 > t0 ? (t1 - t0) * glm::length(d) : 0.0;
}

// Largest Chebyshev distance (voxels) from the star to a voxel centre.
double maxChebyshev(const DustGrid& g, const glm::dvec3& star) {
    const glm::dvec3 s = g.toVoxelCoords(star);
    const glm::dvec3 n(g.dims().nx - 1, g.dims().ny - 1, g.dims().nz - 1);
    const glm::dvec3 far = glm::max(glm::abs(s), glm::abs(n - s));
    return std::max({far.x, far.y, far.z});
}

struct Errors {
    double max = 0.0, mean = 0.0;
};

Errors compare(const DepthGrid& got, const std::function<double(int, int, int)>& want) {
    Errors e;
    const GridDims n = got.dims();
    for (int k = 0; k < n.nz; ++k)
        for (int j = 0; j < n.ny; ++j)
            for (int i = 0; i < n.nx; ++i) {
                const double d = std::abs(static_cast<double>(got.at(i, j, k)) - want(i, j, k));
                e.max = std::max(e.max, d);
                e.mean += d;
            }
    e.mean /= static_cast<double>(n.voxelCount());
    return e;
}

// For uniform dust the sweep is exact whatever the star's position (illumination.cpp: the mean
// depth per parsec it interpolates is then constant); what remains is float32 rounding of the
// stored depth, one rounding per step of a chain of at most K_max steps: K_max * 2^-23 * tau_max
// allows two ulps per step.
double roundingBound(const DustGrid& g, const glm::dvec3& star, double tauMax) {
    return (maxChebyshev(g, star) + 2.0) * std::ldexp(1.0, -23) * tauMax;
}

void expectUniformExact(GridDims n, const Box& box, const glm::dvec3& star) {
    const double sigma = 0.75;
    const DustGrid g = uniform(n, box, sigma);
    const DepthGrid d = computeStarDepth(g, star, k_budget);
    double tauMax = 0.0;
    const Errors e = compare(d, [&](int i, int j, int k) {
        const double tau = sigma * lengthInside(box, star, g.voxelCenter(i, j, k));
        tauMax = std::max(tauMax, tau);
        return tau;
    });
    EXPECT_LE(e.max, roundingBound(g, star, tauMax))
        << "star " << star.x << " " << star.y << " " << star.z;
}

TEST(Illumination, UniformDustStarInside) {
    const Box box{{0, 0, 0}, {8, 8, 8}};
    expectUniformExact({32, 32, 32}, box, {3.13, 4.71, 2.29});     // generic position
    expectUniformExact({32, 32, 32}, box, {4.125, 4.125, 4.125});  // a voxel centre
    expectUniformExact({32, 32, 32}, box, {4.0, 3.0, 5.0});        // a voxel corner
    expectUniformExact({32, 32, 32}, box, {0.01, 7.99, 0.02});     // in the box's margin
    expectUniformExact({24, 40, 16}, Box{{-1, 2, 0}, {6, 10, 4}}, {1.3, 6.2, 1.1});
}

TEST(Illumination, UniformDustNonCubicVoxels) {
    // Voxels of 0.25 x 0.5 x 0.125 pc: the sweep works in voxel coordinates and measures the
    // physical length of each step.
    expectUniformExact({32, 32, 32}, Box{{0, 0, 0}, {8, 16, 4}}, {2.7, 9.1, 1.3});
    expectUniformExact({32, 32, 32}, Box{{0, 0, 0}, {8, 16, 4}}, {-5.0, 20.1, 2.0});
}

TEST(Illumination, UniformDustStarOutside) {
    // Outside: tau = sigma * (the length of the segment inside the box). Beside a face, beyond a
    // corner and an edge, grazing a face from just outside it, and very far away (parallel light).
    const Box box{{0, 0, 0}, {8, 8, 8}};
    for (const glm::dvec3& star :
         {glm::dvec3(-3.3, 4.2, 5.1), glm::dvec3(12.0, -4.0, 3.0), glm::dvec3(-2.0, -2.0, -2.0),
          glm::dvec3(4.1, 30.0, 3.9), glm::dvec3(8.1, 4.0, 4.0), glm::dvec3(1e7, 2e6, -3e6)})
        expectUniformExact({32, 32, 32}, box, star);
}

// A generated nebula (bubble, shell, cloud, noise) against the brute-force ray march.
DustGrid nebula(int resolution) {
    scene::DustGeneratorRecipe r;
    r.resolution = resolution;
    r.noiseOctaves = 2;
    // The sweep's convergence rate is measured on grids of 24^3 and 48^3, so the dust must be
    // resolved there: unwarped fBm of modest contrast (the ridged sheets and the warp of the
    // default recipe, issue 22, are a voxel thin at these sizes, and so is its fade at the box's
    // faces, 0.3 pc here). The contrast is the one the generator gave before issue 22 at its
    // default (density *= 1 + 0.6 * fractal, the fractal's RMS about 0.2: ln density's standard
    // deviation about 0.12); at 0.6 the sweep's mean error at 48^3 is 3.9% of the mean depth.
    r.edgeFalloff = 0.0;
    r.noiseAmplitude = 0.12;
    r.noiseFrequency = 4.0;
    r.noiseRidge = 0.0;
    r.noiseWarp = 0.0;
    r.center = {0.1, -0.05, 0.1};
    return generateNebula(r, Box{{-2, -2, -2}, {4, 4, 4}}, 1.0, k_budget);
}

TEST(Illumination, MatchesBruteForceRayMarch) {
    // The reference marches 8 samples per voxel from the star to every voxel centre.
    const glm::dvec3 starInside(0.23, -0.11, 0.31);
    const glm::dvec3 starOutside(-3.1, 0.4, 2.6);
    for (const glm::dvec3& star : {starInside, starOutside}) {
        Errors e[2];
        double meanDepth = 0.0;
        for (int level = 0; level < 2; ++level) {
            const DustGrid g = nebula(level == 0 ? 24 : 48);
            const DepthGrid sweep = computeStarDepth(g, star, k_budget);
            const DepthGrid ref = rayMarchStarDepth(g, star, 8.0, k_budget);
            e[level] = compare(
                sweep, [&](int i, int j, int k) { return static_cast<double>(ref.at(i, j, k)); });
            if (level == 1) {
                for (float v : ref.values()) meanDepth += static_cast<double>(v);
                meanDepth /= static_cast<double>(ref.values().size());
            }
        }
        // First order: halving h halves the error, up to the log of the cone tip,
        // (1 + ln 48) / (2 (1 + ln 24)) = 0.58.
        // The sweep is first order in h (illumination.cpp): halving h ideally halves the error.
        // These grids are coarse for the recipe (the shell, 0.16 pc, and the cloud's front,
        // 0.1 pc, are a voxel wide at 24^3), so the rate is approached from above: measured
        // ratios are 0.48 (star inside) and 0.64 (outside, longer paths through the cloud).
        // Requiring 0.7 asks that the error fall at least as h^0.5.
        EXPECT_LT(e[1].mean, 0.7 * e[0].mean) << e[0].mean << " -> " << e[1].mean;
        // And it is small: under 2% of the mean depth at 48^3 (measured 0.6% and 1.4%).
        EXPECT_LT(e[1].mean, 0.02 * meanDepth) << e[1].mean << " vs " << meanDepth;
        RecordProperty("mean_error_48", std::to_string(e[1].mean));
    }
}

TEST(Illumination, PerPyramidLevel) {
    // Every level of uniform dust is the same uniform dust, so each level's depths are exact.
    const double sigma = 0.625;
    const DustGrid g = uniform({32, 32, 32}, Box{{0, 0, 0}, {8, 8, 8}}, sigma);
    const DustPyramid p(g, 4, k_budget);
    const glm::dvec3 star(3.3, 4.6, 4.2);
    const StarIllumination light(p, star, k_budget);
    ASSERT_EQ(light.levelCount(), 4);
    for (int i = 0; i < 4; ++i) {
        const DustGrid& level = p.level(i);
        const DepthGrid& d = light.level(i);
        EXPECT_EQ(d.dims(), level.dims());
        EXPECT_EQ(d.box(), level.box());
        const Errors e = compare(d, [&](int x, int y, int z) {
            return sigma * glm::length(level.voxelCenter(x, y, z) - star);
        });
        EXPECT_LE(e.max, roundingBound(level, star, sigma * 8.0 * std::sqrt(3.0))) << "level " << i;
    }
}

TEST(Illumination, EmptySpaceAndStarOnVoxelCentreOfSingleVoxel) {
    const DustGrid empty = uniform({8, 8, 8}, Box{}, 0.0);
    const DepthGrid d = computeStarDepth(empty, {0.3, 0.3, 0.3}, k_budget);
    for (float v : d.values()) EXPECT_EQ(v, 0.0f);
    const DustGrid one = uniform({1, 1, 1}, Box{{0, 0, 0}, {2, 2, 2}}, 1.0);
    EXPECT_NEAR(computeStarDepth(one, {1, 1, 1}, k_budget).at(0, 0, 0), 0.0, 1e-12);
    EXPECT_NEAR(computeStarDepth(one, {1, 1, 3}, k_budget).at(0, 0, 0), 1.0, 1e-5);
}

}  // namespace
}  // namespace dustdome::volumes
