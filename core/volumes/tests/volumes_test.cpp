// Grids, boxes, sampling, the memory budget, Perlin noise, the generator, the pyramid and
// axisymmetric volumes (issue 5 items 1, 2, 3, 5, 6).
#include "dustdome/base/hash.h"
#include "dustdome/volumes/axisymmetric.h"
#include "dustdome/volumes/generator.h"
#include "dustdome/volumes/illumination.h"
#include "dustdome/volumes/perlin.h"
#include "dustdome/volumes/pyramid.h"

#include "dustdome/testing/error_of.h"

#include <gtest/gtest.h>

#include <tbb/task_arena.h>

#include <glm/geometric.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <numbers>
#include <random>
#include <vector>

namespace dustdome::volumes {
namespace {

const MemoryBudget k_budget(std::uint64_t{4} << 30);

using dustdome::testing::errorOf;

// ---- grids and boxes ----------------------------------------------------------------------

TEST(Grid, VoxelCentresAndCoordinates) {
    const DustGrid g({4, 2, 8}, Box{{-1, 0, 2}, {2, 1, 4}}, k_budget);
    EXPECT_EQ(g.voxelCenter(0, 0, 0), glm::dvec3(-0.75, 0.25, 2.25));
    EXPECT_EQ(g.voxelCenter(3, 1, 7), glm::dvec3(0.75, 0.75, 5.75));
    EXPECT_EQ(g.toVoxelCoords(g.voxelCenter(2, 1, 5)), glm::dvec3(2, 1, 5));
    EXPECT_DOUBLE_EQ(g.voxelLength(), 0.5);
    // Non-cubic voxels: the geometric-mean edge.
    const DustGrid h({2, 2, 2}, Box{{0, 0, 0}, {1, 2, 4}}, k_budget);
    EXPECT_DOUBLE_EQ(h.voxelLength(), std::cbrt(0.5 * 1.0 * 2.0));
}

TEST(Grid, TrilinearSamplingClampedInsideZeroOutside) {
    DustGrid g({2, 2, 2}, Box{{0, 0, 0}, {2, 2, 2}}, k_budget);
    for (int k = 0; k < 2; ++k)
        for (int j = 0; j < 2; ++j)
            for (int i = 0; i < 2; ++i) g.at(i, j, k) = static_cast<float>(i + 2 * j + 4 * k);
    EXPECT_FLOAT_EQ(g.sample({0.5, 0.5, 0.5}), 0.0f);
    EXPECT_FLOAT_EQ(g.sample({1.5, 1.5, 1.5}), 7.0f);
    EXPECT_FLOAT_EQ(g.sample({1.0, 1.0, 1.0}), 3.5f);  // the mean of all eight
    EXPECT_FLOAT_EQ(g.sample({1.0, 0.5, 0.5}), 0.5f);
    EXPECT_FLOAT_EQ(g.sample({0.1, 0.2, 0.3}), 0.0f);  // margin: clamped to the edge voxel
    EXPECT_FLOAT_EQ(g.sample({1.9, 1.9, 1.9}), 7.0f);
    EXPECT_FLOAT_EQ(g.sample({2.01, 1.0, 1.0}), 0.0f);  // outside the box
    EXPECT_FLOAT_EQ(g.sample({-0.01, 1.0, 1.0}), 0.0f);
    // RGB emission samples alike, per channel.
    EmissionGrid e({2, 1, 1}, Box{{0, 0, 0}, {2, 1, 1}}, k_budget);
    e.at(0, 0, 0) = glm::vec3(1.0f, 0.0f, 2.0f);
    e.at(1, 0, 0) = glm::vec3(3.0f, 1.0f, 2.0f);
    EXPECT_EQ(e.sample({1.0, 0.5, 0.5}), glm::vec3(2.0f, 0.5f, 2.0f));
    EXPECT_EQ(e.sample({0.2, 0.5, 0.5}), glm::vec3(1.0f, 0.0f, 2.0f));
}

TEST(Grid, MemoryBudgetRefusesWithAClearMessage) {
    EXPECT_EQ(
        errorOf([] {
            DustGrid g({4096, 4096, 4096}, Box{}, MemoryBudget(std::uint64_t{1} << 30), "density");
        }),
        "volume 'density' (4096x4096x4096 float32) needs 256.0 GiB, more than the memory "
        "budget of 1.0 GiB; lower the resolution or raise the budget (--memory-budget)");
    EXPECT_EQ(errorOf([] {
                  EmissionGrid g({1024, 1024, 512}, Box{}, MemoryBudget(std::uint64_t{1} << 30),
                                 "emission");
              }),
              "volume 'emission' (1024x1024x512 3 x float32) needs 6.0 GiB, more than the memory "
              "budget of 1.0 GiB; lower the resolution or raise the budget (--memory-budget)");
    // Exactly at the budget is fine.
    EXPECT_NO_THROW(DustGrid({16, 16, 16}, Box{}, MemoryBudget(16 * 16 * 16 * 4)));
    EXPECT_GT(MemoryBudget::system().bytes(), std::uint64_t{1} << 26);
    EXPECT_EQ(errorOf([] {
                  DustGrid g({4, 0, 4}, Box{}, k_budget, "density");
              }),
              "volume 'density': dimensions 4x0x4 must be positive");
    EXPECT_EQ(errorOf([] {
                  DustGrid g({4, 4, 4}, Box{{0, 0, 0}, {1, -1, 1}}, k_budget, "d");
              }),
              "volume 'd': box origin (0, 0, 0) size (1, -1, 1) pc: every size must be positive "
              "and finite");
}

// ---- Perlin noise -------------------------------------------------------------------------

TEST(Perlin, ZeroOnTheLatticeAndPeriodic) {
    const PerlinNoise n(7);
    for (int i = -3; i < 4; ++i)
        EXPECT_EQ(n.noise({i, 2 * i + 1, -i}), 0.0);  // every gradient term vanishes
    const glm::dvec3 p(0.3, 1.7, 2.2);
    // Equal up to the rounding of the shifted coordinates (256 * 2^-52 ~ 6e-14, times a gradient
    // of a few units).
    EXPECT_NEAR(n.noise(p), n.noise(p + glm::dvec3(256, -512, 256)), 1e-12);
}

TEST(Perlin, SmoothAcrossCellFaces) {
    // Perlin 2002's quintic fade makes noise C2: the one-sided derivatives at a cell face agree
    // to the finite-difference truncation error O(h^2 * f''') rather than O(1).
    const PerlinNoise n(3);
    const double h = 1e-4;
    for (double y : {0.2, 0.5, 0.9}) {
        const glm::dvec3 face(5.0, y, 0.4);
        const double left = (n.noise(face) - n.noise(face - glm::dvec3(h, 0, 0))) / h;
        const double right = (n.noise(face + glm::dvec3(h, 0, 0)) - n.noise(face)) / h;
        // The difference of the one-sided slopes is h * f'' (the second derivative is bounded by
        // a few units for this noise); a kink would give O(1).
        EXPECT_NEAR(left, right, 1e-2);
    }
}

TEST(Perlin, RowEvaluationIsBitIdentical) {
    const PerlinNoise n(11);
    std::vector<double> xs, row(200);
    for (int i = 0; i < 200; ++i) xs.push_back(-3.0 + 0.0371 * i);  // crosses many cells
    n.fractalRow(xs.data(), 200, 1.37, -0.42, 5, 0.55, row.data());
    for (int i = 0; i < 200; ++i)
        ASSERT_EQ(row[static_cast<std::size_t>(i)],
                  n.fractal({xs[static_cast<std::size_t>(i)], 1.37, -0.42}, 5, 0.55))
            << i;
}

TEST(Perlin, SeedsGiveDifferentNoiseAndMeanIsZero) {
    const PerlinNoise a(1), b(2);
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> u(0.0, 64.0);
    double sum = 0.0, sum2 = 0.0, diff = 0.0, maxAbs = 0.0;
    const int count = 20000;
    for (int s = 0; s < count; ++s) {
        const glm::dvec3 p(u(rng), u(rng), u(rng));
        const double v = a.noise(p);
        sum += v;
        sum2 += v * v;
        diff += std::abs(v - b.noise(p));
        maxAbs = std::max(maxAbs, std::abs(v));
    }
    const double mean = sum / count, sd = std::sqrt(sum2 / count - mean * mean);
    EXPECT_LT(std::abs(mean), 5.0 * sd / std::sqrt(count));  // 5 sigma
    EXPECT_GT(diff / count, 0.5 * sd);                       // independent seeds differ
    // Improved noise with the 12 edge gradients is bounded by about 1 (the interpolant of
    // |gradient . offset| <= sqrt(2) * 0.5 per corner, attenuated by the fades).
    EXPECT_LE(maxAbs, 1.1);
}

// ---- generator ----------------------------------------------------------------------------

scene::DustGeneratorRecipe smoothRecipe() {
    scene::DustGeneratorRecipe r;
    r.noiseAmplitude = 0.0;
    r.cloudEdgeWidth = 0.1;
    r.edgeFalloff = 0.0;  // the profile alone (FadesToZeroAtTheBoxFaces tests the fade)
    return r;
}

TEST(Generator, ProfileFollowsTheRecipe) {
    const Box box{{-2, -2, -2}, {4, 4, 4}};  // half extent 2 pc: recipe lengths are x 2 pc
    const scene::DustGeneratorRecipe r = smoothRecipe();
    const NebulaDensity f(r, box);
    EXPECT_DOUBLE_EQ(f({0, 0, 0}), r.bubbleDensity);  // inside the bubble
    const double shell = 2.0 * (r.bubbleRadius + r.shellThickness);
    EXPECT_NEAR(f({0, shell, 0}), 1.0, 1e-12);  // the shell's peak
    // The sharp rise: half-way through the shell, the quintic smoothstep is at 1/2.
    const double mid = 2.0 * (r.bubbleRadius + 0.5 * r.shellThickness);
    EXPECT_NEAR(f({0, mid, 0}), r.bubbleDensity + 0.5 * (1.0 - r.bubbleDensity), 1e-12);
    // Exponential fall-off beyond the shell (+x is away from the cloud, which lies toward -z).
    const double l = 2.0 * r.falloffLength;
    EXPECT_NEAR(f({shell + l, 0, 0}) / f({shell, 0, 0}), std::exp(-1.0), 1e-12);
    // The far side: the dense cloud toward -z, half density at its front.
    EXPECT_NEAR(f({0, 0, -1.99}), r.cloudDensity, 1e-12);
    const double front = 2.0 * r.cloudDistance;
    const double nebulaAtFront = std::exp(-(front - shell) / l);
    EXPECT_NEAR(f({0, 0, -front}), 0.5 * (nebulaAtFront + r.cloudDensity), 1e-12);
}

// Issue 22: noise_amplitude is the standard deviation of ln(density / smooth profile), whatever the
// octaves, ridge and warp (generator_recipe.h). The normalization is measured on a 24^3 lattice
// (generator.cpp, k_normSamples); the voxels sample the same realization of the field, so the
// lattice's and the voxels' estimates differ only by sampling error. For N independent samples the
// standard error of a standard deviation is sigma * sqrt((kappa - 1) / (4N)) (kappa the kurtosis)
// and of a mean sigma / sqrt(N); the two estimates' difference has the sum of both variances.
// Neighbouring samples are correlated, which makes the two estimates of one realization closer,
// not further apart, so 4 of these standard errors bound the difference.
TEST(Generator, LogDensityRmsIsTheNoiseAmplitude) {
    struct Case {
        const char* name;
        scene::DustGeneratorRecipe r;
        Box box;
    };
    std::vector<Case> cases;
    for (const std::string& name : scene::recipeNames())
        cases.push_back({name.c_str(), scene::namedRecipe(name), Box{{-5, -5, -5}, {10, 10, 10}}});
    scene::DustGeneratorRecipe fbm;  // plain fBm: the row-at-a-time path
    fbm.noiseRidge = 0.0;
    fbm.noiseWarp = 0.0;
    fbm.noiseAmplitude = 0.5;
    fbm.seed = 4;
    cases.push_back({"fbm", fbm, Box{{0, 1, 2}, {3, 2, 3}}});
    scene::DustGeneratorRecipe strong = scene::namedRecipe("filaments");
    strong.noiseAmplitude = 2.5;
    strong.seed = 77;
    strong.noiseFrequency = 6.0;
    cases.push_back({"strong", strong, Box{{-1, -1, -1}, {2, 2, 2}}});
    for (Case& c : cases) {
        c.r.resolution = 48;
        const double depth = 0.7;
        const DustGrid g = generateNebula(c.r, c.box, depth, k_budget);
        const NebulaDensity f(c.r, c.box);
        std::vector<double> logs;
        const GridDims n = g.dims();
        for (int k = 0; k < n.nz; ++k)
            for (int j = 0; j < n.ny; ++j)
                for (int i = 0; i < n.nx; ++i)
                    logs.push_back(std::log(double(g.at(i, j, k)) /
                                            (depth * f.smooth(g.voxelCenter(i, j, k)))));
        double mean = 0.0;
        for (double v : logs) mean += v;
        mean /= double(logs.size());
        double m2 = 0.0, m4 = 0.0;
        for (double v : logs) {
            m2 += (v - mean) * (v - mean);
            m4 += std::pow(v - mean, 4);
        }
        m2 /= double(logs.size());
        m4 /= double(logs.size());
        const double sd = std::sqrt(m2), kurtosis = m4 / (m2 * m2);
        const double inv = 1.0 / (24.0 * 24.0 * 24.0) + 1.0 / double(logs.size());
        const double a = c.r.noiseAmplitude;
        const double sdTolerance = 4.0 * a * std::sqrt((kurtosis - 1.0) / 4.0 * inv);
        const double meanTolerance = 4.0 * a * std::sqrt(inv);
        EXPECT_NEAR(sd, a, sdTolerance) << c.name << " kurtosis " << kurtosis;
        // The -amp^2/2 shift of the lognormal (Padoan, Nordlund & Jones 1997).
        EXPECT_NEAR(mean, -0.5 * a * a, meanTolerance) << c.name;
    }
}

// Interior voxels: those deeper than edgeFalloff inside every face, where the fade is 1.
std::vector<double> interiorDensities(const DustGrid& g, const NebulaDensity& f) {
    std::vector<double> v;
    const GridDims n = g.dims();
    for (int k = 0; k < n.nz; ++k)
        for (int j = 0; j < n.ny; ++j)
            for (int i = 0; i < n.nx; ++i)
                if (f.edge(g.voxelCenter(i, j, k)) == 1.0) v.push_back(double(g.at(i, j, k)));
    return v;
}

double percentile(std::vector<double> v, double p) {
    const auto at = v.begin() + std::ptrdiff_t(p * double(v.size() - 1));
    std::nth_element(v.begin(), at, v.end());
    return *at;
}

// Issue 22: the structured recipes span at least two decades of density between their 5th and
// 95th percentiles, measured inside the edge fade (which would add small values of its own).
TEST(Generator, RecipesSpanTwoDecades) {
    const Box box{{-5, -5, -5}, {10, 10, 10}};
    for (const std::string& name : scene::recipeNames()) {
        scene::DustGeneratorRecipe r = scene::namedRecipe(name);
        r.resolution = 64;
        const DustGrid g = generateNebula(r, box, 1.0, k_budget);
        const std::vector<double> v = interiorDensities(g, NebulaDensity(r, box));
        ASSERT_GT(v.size(), g.values().size() / 3) << name;
        const double p5 = percentile(v, 0.05), p95 = percentile(v, 0.95);
        EXPECT_GE(std::log10(p95 / p5), 2.0) << name << ": 5th " << p5 << ", 95th " << p95;
    }
}

// Issue 22: no straight edge shows. The fade is the quintic smoothstep from 0 on each face to 1 at
// edgeFalloff inside it (C2; its second derivative is at most 10/sqrt(3) / w^2), and no voxel on
// the box's faces holds more than 1% of the grid's peak at the default resolution, 128 (the face
// voxels' centres are half a voxel inside, where the fade is smoothstep(0.5 / 9.6) = 1.3e-3 with
// the default edge_falloff 0.15; at 64^3 it would be 9.5e-3, and dense dust at a face is close
// to the peak).
TEST(Generator, FadesToZeroAtTheBoxFaces) {
    for (const Box& box : {Box{{-5, -5, -5}, {10, 10, 10}}, Box{{0, 0, 0}, {4, 2, 3}}}) {
        for (const std::string& name : scene::recipeNames()) {
            scene::DustGeneratorRecipe r = scene::namedRecipe(name);
            r.resolution = 128;
            const DustGrid g = generateNebula(r, box, 1.0, k_budget);
            const GridDims n = g.dims();
            double peak = 0.0, face = 0.0;
            for (int k = 0; k < n.nz; ++k)
                for (int j = 0; j < n.ny; ++j)
                    for (int i = 0; i < n.nx; ++i) {
                        const double v = g.at(i, j, k);
                        peak = std::max(peak, v);
                        if (i == 0 || j == 0 || k == 0 || i == n.nx - 1 || j == n.ny - 1 ||
                            k == n.nz - 1)
                            face = std::max(face, v);
                    }
            EXPECT_LE(face, 0.01 * peak) << name << " in " << box.size.x << " x " << box.size.y;
            // The ramp along a line into the box from its -x face, away from the other faces.
            const NebulaDensity f(r, box);
            const double half = 0.5 * std::max({box.size.x, box.size.y, box.size.z});
            const double w = r.edgeFalloff * half, h = w / 200.0;
            const glm::dvec3 start = box.center() - glm::dvec3(0.5 * box.size.x, 0.0, 0.0);
            EXPECT_EQ(f.edge(start), 0.0) << name;
            double last = 0.0;
            for (int s = 1; s <= 220; ++s) {
                const glm::dvec3 x = start + glm::dvec3(s * h, 0, 0);
                const double e = f.edge(x);
                EXPECT_GE(e, last) << name << " step " << s;
                const double curvature =
                    (f.edge(x + glm::dvec3(h, 0, 0)) - 2.0 * e + f.edge(x - glm::dvec3(h, 0, 0))) /
                    (h * h);
                EXPECT_LE(std::abs(curvature), 10.0 / std::sqrt(3.0) / (w * w) * 1.001)
                    << name << " step " << s;
                last = e;
            }
            EXPECT_EQ(last, 1.0) << name;
        }
    }
}

// Issue 22: each recipe generates deterministically from its seed, whatever the thread count.
TEST(Generator, RecipesAreDeterministicForTheirSeed) {
    const Box box{{0, 0, 0}, {2, 1, 2}};
    auto hash = [&](scene::DustGeneratorRecipe r, std::uint32_t seed) {
        r.resolution = 32;
        r.seed = seed;
        const DustGrid g = generateNebula(r, box, 1.5, k_budget);
        return StableHash().bytes(g.values().data(), g.bytes()).value();
    };
    for (const std::string& name : scene::recipeNames()) {
        const scene::DustGeneratorRecipe r = scene::namedRecipe(name);
        const std::uint64_t h = hash(r, r.seed);
        EXPECT_EQ(hash(r, r.seed), h) << name;
        std::uint64_t serial = 0;
        tbb::task_arena(1).execute([&] { serial = hash(r, r.seed); });
        EXPECT_EQ(serial, h) << name;
        EXPECT_NE(hash(r, r.seed + 1), h) << name;
    }
}

// A row of voxels evaluated together (sharing the lattice cells' hashes) is operator() bit for
// bit, for every recipe (warped, ridged) and for plain fBm.
TEST(Generator, RowIsBitIdenticalToPointEvaluation) {
    const Box box{{-1, 0, 2}, {3, 2, 2}};
    std::vector<scene::DustGeneratorRecipe> recipes;
    for (const std::string& name : scene::recipeNames())
        recipes.push_back(scene::namedRecipe(name));
    recipes.push_back(recipes[0]);
    recipes.back().noiseWarp = 0.0;
    recipes.back().noiseRidge = 0.0;
    for (const scene::DustGeneratorRecipe& r : recipes) {
        const NebulaDensity f(r, box);
        std::vector<glm::dvec3> points;
        for (int i = 0; i < 97; ++i) points.emplace_back(-1.0 + 3.0 * (i + 0.5) / 97, 0.73, 2.91);
        std::vector<double> row(points.size());
        f.row(points.data(), int(points.size()), row.data());
        for (std::size_t i = 0; i < points.size(); ++i)
            ASSERT_EQ(row[i], f(points[i])) << "point " << i << " ridge " << r.noiseRidge;
    }
}

TEST(Generator, UnknownRecipeSuggestsAName) {
    EXPECT_EQ(errorOf([] { (void)scene::namedRecipe("filament"); }),
              "unknown generator recipe 'filament' (did you mean 'filaments'?); known: bubble, "
              "filaments, globule, cavity");
    EXPECT_EQ(errorOf([] { (void)scene::namedRecipe("nebula"); }),
              "unknown generator recipe 'nebula'; known: bubble, filaments, globule, cavity");
}

TEST(Generator, DeterministicForASeed) {
    scene::DustGeneratorRecipe r;
    r.resolution = 24;
    const Box box{{0, 0, 0}, {2, 1, 2}};
    auto hash = [&](std::uint32_t seed) {
        r.seed = seed;
        const DustGrid g = generateNebula(r, box, 1.5, k_budget);
        return StableHash().bytes(g.values().data(), g.bytes()).value();
    };
    EXPECT_EQ(hash(9), hash(9));
    EXPECT_NE(hash(9), hash(10));
    r.seed = 9;
    const DustGrid g = generateNebula(r, box, 1.5, k_budget);
    EXPECT_EQ(g.dims(), (GridDims{24, 12, 24}));  // resolution along the longest edge
    const NebulaDensity f(r, box);
    EXPECT_FLOAT_EQ(g.at(3, 7, 11), static_cast<float>(1.5 * f(g.voxelCenter(3, 7, 11))));
}

TEST(Generator, RejectsBadRecipes) {
    scene::DustGeneratorRecipe r;
    r.shellThickness = -0.1;
    EXPECT_EQ(errorOf([&] { validateRecipe(r); }),
              "generator: shellThickness must be > 0 (got -0.1)");
    r = {};
    r.cloudDirection = glm::dvec3(0.0);
    EXPECT_EQ(errorOf([&] { validateRecipe(r); }),
              "generator: cloudDirection must be a non-zero finite vector; its length is (got 0)");
    r = {};
    r.noiseOctaves = 40;
    EXPECT_EQ(errorOf([&] { validateRecipe(r); }),
              "generator: noiseOctaves must be in 0..16 (got 40)");
    r = {};
    r.resolution = 0;
    EXPECT_EQ(errorOf([&] { validateRecipe(r); }), "generator: resolution must be >= 1 (got 0)");
}

// Issue 5 item 2: the same nebula at 64^3 and 256^3 gives the same optical depth along a ray,
// within the trilinear interpolation error. For multilinear interpolation on a grid of spacing h
// the error at a point is at most sum_a h^2/8 max_cell |d^2 f / dx_a^2| (per-axis linear
// interpolation error), and h^2/8 f'' is |f(x + h/2) - 2 f(x) + f(x - h/2)| / 2. The bound below
// integrates that along the ray, the maximum over the cell taken over the point and its
// neighbours half a voxel away on each axis.
double interpolationBound(const NebulaDensity& f, double scale, const glm::dvec3& a,
                          const glm::dvec3& b, double h) {
    const int steps = 2000;
    const glm::dvec3 d = b - a;
    const double ds = glm::length(d) / steps;
    double bound = 0.0;
    for (int s = 0; s < steps; ++s) {
        const glm::dvec3 x = a + d * ((s + 0.5) / steps);
        double worst = 0.0;
        for (int o = 0; o < 7; ++o) {
            glm::dvec3 y = x;
            if (o > 0) y[(o - 1) / 2] += (o % 2 ? 0.5 : -0.5) * h;
            double sum = 0.0;
            for (int axis = 0; axis < 3; ++axis) {
                glm::dvec3 e(0.0);
                e[axis] = 0.5 * h;
                sum += std::abs(f(y + e) - 2.0 * f(y) + f(y - e)) / 2.0;
            }
            worst = std::max(worst, sum);
        }
        bound += scale * worst * ds;
    }
    return bound;
}

TEST(Generator, ResolutionIndependent) {
    scene::DustGeneratorRecipe r;
    r.noiseOctaves = 2;  // the finest octave must be resolved at 64^3 (8 cycles, 8 voxels each)
    // Ridged noise has a crease on the noise's zero set (|n|), which no grid resolves (its sheets
    // are thinner at every resolution), and the domain warp compresses features locally beyond
    // the finest octave's frequency: this test of interpolation error is of unwarped fBm.
    r.noiseRidge = 0.0;
    r.noiseWarp = 0.0;
    // And a contrast whose curvature 64^3 resolves: exp(a n) has second derivative
    // a^2 n'^2 + a n'' times itself, so the bound grows as a^2 (measured under 10% at a = 0.9).
    r.noiseAmplitude = 0.9;
    r.noiseFrequency = 4.0;
    const Box box{{-3, -3, -3}, {6, 6, 6}};
    const double tauPerPc = 0.8;
    r.resolution = 64;
    const DustGrid coarse = generateNebula(r, box, tauPerPc, k_budget);
    r.resolution = 256;
    const DustGrid fine = generateNebula(r, box, tauPerPc, k_budget);
    // The per-voxel depth comes from the voxel size: 4x longer voxels, 4x the depth per voxel.
    EXPECT_DOUBLE_EQ(coarse.voxelLength(), 4.0 * fine.voxelLength());
    const NebulaDensity f(r, box);
    for (const auto& [a, b] : {std::pair{glm::dvec3(-3, -0.4, 0.3), glm::dvec3(3, 0.7, -0.2)},
                               std::pair{glm::dvec3(0.1, 0.2, 3), glm::dvec3(-0.3, 0.1, -3)},
                               std::pair{glm::dvec3(-3, -3, -3), glm::dvec3(3, 3, 3)}}) {
        // Enough midpoint samples that the quadrature error is far below the interpolation's.
        const double t64 = rayMarchDepth(coarse, a, b, 32.0);
        const double t256 = rayMarchDepth(fine, a, b, 8.0);
        const double bound = interpolationBound(f, tauPerPc, a, b, coarse.voxelLength()) +
                             interpolationBound(f, tauPerPc, a, b, fine.voxelLength());
        EXPECT_LE(std::abs(t64 - t256), bound) << "t64 " << t64 << " t256 " << t256;
        // The bound is a worst case (no cancellation along the ray; measured differences are
        // 0.1-0.2% of the depth), yet under 10% of the depth, so the check has teeth.
        EXPECT_LT(bound, 0.1 * t256);
    }
}

// ---- pyramid ------------------------------------------------------------------------------

TEST(Pyramid, UniformDustKeepsDepthPerParsecAndDoublesVoxelDepth) {
    DustGrid g({16, 8, 4}, Box{{0, 0, 0}, {4, 2, 1}}, k_budget);
    std::fill(g.values().begin(), g.values().end(), 0.3f);
    const DustPyramid p(g, 3, k_budget);
    ASSERT_EQ(p.levelCount(), 3);
    for (int i = 0; i < 3; ++i) {
        for (float v : p.level(i).values()) EXPECT_FLOAT_EQ(v, 0.3f);
        // Paper 000 section 4.2: twice the average per level, i.e. the per-voxel depth doubles.
        EXPECT_DOUBLE_EQ(p.level(i).voxelLength() * 0.3, 0.3 * 0.25 * std::pow(2.0, i));
        EXPECT_EQ(p.level(i).box(), g.box());
    }
    EXPECT_EQ(p.level(2).dims(), (GridDims{4, 2, 1}));
}

TEST(Pyramid, AveragesEightVoxels) {
    DustGrid g({2, 2, 2}, Box{}, k_budget);
    for (std::size_t i = 0; i < 8; ++i) g.values()[i] = static_cast<float>(i);
    const DustGrid c = downsample(g, k_budget);
    EXPECT_EQ(c.dims(), (GridDims{1, 1, 1}));
    EXPECT_FLOAT_EQ(c.at(0, 0, 0), 3.5f);
    // Per-voxel depth: 2 x the average of the fine per-voxel depths (paper 000 section 4.2).
    EXPECT_DOUBLE_EQ(static_cast<double>(c.at(0, 0, 0)) * c.voxelLength(),
                     2.0 * 3.5 * g.voxelLength());
}

TEST(Pyramid, OddSizesConserveDustContent) {
    DustGrid g({7, 5, 3}, Box{{1, 2, 3}, {3.5, 2.5, 1.5}}, k_budget);
    std::mt19937 rng(2);
    std::uniform_real_distribution<float> u(0.0f, 2.0f);
    for (float& v : g.values()) v = u(rng);
    ASSERT_EQ(maxPyramidLevels(g.dims()), 4);  // 7 -> 4 -> 2 -> 1
    const DustPyramid p(g, 4, k_budget);
    EXPECT_EQ(p.level(1).dims(), (GridDims{4, 3, 2}));
    EXPECT_EQ(p.level(3).dims(), (GridDims{1, 1, 1}));
    // The coarse box grows to whole coarse voxels; the voxel edge doubles exactly.
    EXPECT_EQ(p.level(1).box().origin, g.box().origin);
    EXPECT_EQ(p.level(1).box().size, glm::dvec3(4.0, 3.0, 2.0));
    EXPECT_EQ(p.level(1).voxelSize(), 2.0 * g.voxelSize());
    for (int i = 1; i < 4; ++i)
        EXPECT_NEAR(dustContent(p.level(i)), dustContent(g), 1e-5 * dustContent(g));
    // The corner voxel of level 1 at the odd edge averages 2 real voxels and 6 of empty space.
    EXPECT_FLOAT_EQ(p.level(1).at(3, 2, 1), g.at(6, 4, 2) / 8.0f);
    EXPECT_EQ(errorOf([&] { DustPyramid q(g, 5, k_budget); }),
              "pyramid: 5 levels asked for a 7x5x3 volume, which has 1 to 4 (halving down to one "
              "voxel)");
}

// ---- axisymmetric volumes -----------------------------------------------------------------

TEST(Axisymmetric, AxisFromInclinationAndOrientation) {
    auto axis = [](double i, double o) {
        AxisymmetricPlacement p;
        p.inclinationDeg = i;
        p.orientationDeg = o;
        return p.axis();
    };
    auto near = [](glm::dvec3 a, glm::dvec3 b) { return glm::length(a - b) < 1e-12; };
    EXPECT_TRUE(near(axis(90, 0), {0, 1, 0}));    // in the image plane, up
    EXPECT_TRUE(near(axis(90, 90), {-1, 0, 0}));  // counterclockwise as seen: to the left
    EXPECT_TRUE(near(axis(0, 37), {0, 0, 1}));    // toward the viewer at +Z
    const double c = std::cos(std::numbers::pi / 3), s = std::sin(std::numbers::pi / 3);
    EXPECT_TRUE(near(axis(60, 0), {0, s, c}));
    AxisymmetricPlacement bad;
    bad.up = {0, 0, 2};
    EXPECT_EQ(errorOf([&] { bad.axis(); }),
              "axisymmetric placement: 'up' must not be parallel to the line of sight");
}

AxisymmetricMap testMap() {
    AxisymmetricMap m;
    m.nr = 16;
    m.nz = 32;
    m.radius = 2.0;
    m.halfHeight = 2.0;
    m.values.resize(16 * 32);
    for (int j = 0; j < 32; ++j)
        for (int i = 0; i < 16; ++i)  // a ring that is brighter above the equator
            m.values[static_cast<std::size_t>(i + 16 * j)] =
                static_cast<float>((i + 1) * (j < 16 ? 1 : 3));
    return m;
}

TEST(Axisymmetric, RevolvesTheMapAroundThePlacedAxis) {
    const AxisymmetricMap map = testMap();
    AxisymmetricPlacement place;
    place.center = {0.1, -0.2, 0.05};
    place.inclinationDeg = 50;
    place.orientationDeg = 30;
    const Box box{{-2, -2, -2}, {4, 4, 4}};
    const Grid<float> g = revolveMap(map, place, {20, 20, 20}, box, k_budget, "dust map");
    const glm::dvec3 axis = place.axis();
    for (const auto& ijk : {glm::ivec3(3, 4, 5), glm::ivec3(10, 10, 10), glm::ivec3(17, 2, 9)}) {
        const glm::dvec3 d = g.voxelCenter(ijk.x, ijk.y, ijk.z) - place.center;
        const double z = glm::dot(d, axis);
        const double r = glm::length(glm::cross(d, axis));  // distance from the axis
        EXPECT_NEAR(g.at(ijk.x, ijk.y, ijk.z), map.sample(r, z), 1e-5);
    }
    // Rotational symmetry: points at the same (r, z) and any azimuth sample alike.
    const glm::dvec3 u = glm::normalize(glm::cross(axis, glm::dvec3(1, 0, 0)));
    const glm::dvec3 v = glm::cross(axis, u);
    for (double phi = 0.0; phi < 6.2; phi += 0.7) {
        const glm::dvec3 p =
            place.center + 0.8 * axis + 1.1 * (std::cos(phi) * u + std::sin(phi) * v);
        EXPECT_NEAR(map.sample(1.1, 0.8),
                    map.sample(glm::length(glm::cross(p - place.center, axis)),
                               glm::dot(p - place.center, axis)),
                    1e-9);
    }
    // Above the equator (z > 0) is 3x brighter than below: the axis points where it should.
    const glm::dvec3 up = place.center + 1.0 * axis, down = place.center - 1.0 * axis;
    const glm::dvec3 cu = g.toVoxelCoords(up), cd = g.toVoxelCoords(down);
    EXPECT_GT(g.sample(up), 2.0f * g.sample(down)) << cu.x << " " << cd.x;
}

TEST(Axisymmetric, GasMapGivesEmission) {
    const AxisymmetricMap map = testMap();
    const glm::vec3 colour(0.2f, 1.0f, 0.5f);
    const EmissionGrid e =
        revolveEmission(map, {}, colour, {8, 8, 8}, Box{{-2, -2, -2}, {4, 4, 4}}, k_budget);
    const Grid<float> d =
        revolveMap(map, {}, {8, 8, 8}, Box{{-2, -2, -2}, {4, 4, 4}}, k_budget, "m");
    for (std::size_t i = 0; i < d.values().size(); i += 37)
        EXPECT_EQ(e.values()[i], d.values()[i] * colour);
    AxisymmetricMap bad = testMap();
    bad.values[21] = -1.0f;
    bad.values[40] = std::nanf("");
    EXPECT_EQ(
        errorOf([&] { bad.validate("gas map"); }),
        "gas map: 2 map values are negative, NaN or infinite, the first -1 at cell (r 5, z 1)");
}

}  // namespace
}  // namespace dustdome::volumes
