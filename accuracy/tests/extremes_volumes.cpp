// Extremes: volumes (issue 10 item 4): empty grids, one voxel thick, huge values, NaN and
// infinities refused, degenerate boxes. (core/volumes/tests covers reading NaN from VDB files and
// the generator's bad recipes; these cover in-memory grids and the derived pyramid and depths.)
#include "dustdome/testing/error_of.h"
#include "dustdome/volumes/generator.h"
#include "dustdome/volumes/illumination.h"
#include "dustdome/volumes/pyramid.h"
#include "dustdome/volumes/volume_io.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

using namespace dustdome;
using namespace dustdome::volumes;

namespace {
const MemoryBudget k_budget = MemoryBudget::system();
const Box k_box{{-1, -1, -1}, {2, 2, 2}};

bool finiteAndNonNegative(const Grid<float>& g) {
    for (float v : g.values())
        if (!(v >= 0.0f) || std::isnan(v)) return false;
    return true;
}
}  // namespace

TEST(ExtremesVolumes, EmptyDustGivesZeroEverywhere) {
    DustGrid empty({5, 3, 7}, k_box, k_budget, "empty");
    const DustPyramid pyramid(empty, maxPyramidLevels(empty.dims()), k_budget);
    for (int l = 0; l < pyramid.levelCount(); ++l)
        for (float v : pyramid.level(l).values()) EXPECT_EQ(v, 0.0f);
    // A star inside, outside, on a corner of the box: every depth is exactly 0.
    for (const glm::dvec3 star : {glm::dvec3{0.1, 0.2, 0.3}, glm::dvec3{5, -7, 9}, glm::dvec3{1, 1, 1}, glm::dvec3{-1, -1, -1}}) {
        const StarIllumination light(pyramid, star, k_budget);
        for (int l = 0; l < light.levelCount(); ++l)
            for (float v : light.level(l).values()) EXPECT_EQ(v, 0.0f);
    }
    EXPECT_EQ(rayMarchDepth(empty, {-5, 0, 0}, {5, 0, 0}, 4.0), 0.0);
    // A generated nebula with zero depth per parsec is empty too.
    scene::DustGeneratorRecipe r;
    r.resolution = 8;
    const DustGrid generated = generateNebula(r, k_box, 0.0, k_budget);
    for (float v : generated.values()) EXPECT_EQ(v, 0.0f);
}

TEST(ExtremesVolumes, OneVoxelThickGridsAndSingleVoxels) {
    // A 1-voxel-thick sheet and a single voxel: sampling is constant across the thin axis (clamped
    // to the edge voxel inside the box, zero outside), the pyramid stops at one voxel per axis,
    // and the depth through the sheet is exactly value × thickness.
    for (const GridDims dims : {GridDims{6, 6, 1}, GridDims{1, 1, 1}, GridDims{1, 9, 1}}) {
        const Box box{{-1, -1, 0}, {2, 2, 0.01}};
        DustGrid g(dims, box, k_budget, "sheet");
        for (float& v : g.values()) v = 40.0f;
        SCOPED_TRACE(dims.str());
        EXPECT_FLOAT_EQ(g.sample({0.1, 0.2, 0.0}), 40.0f);
        EXPECT_FLOAT_EQ(g.sample({0.1, 0.2, 0.01}), 40.0f);
        EXPECT_EQ(g.sample({0.1, 0.2, 0.0100001}), 0.0f);
        EXPECT_NEAR(rayMarchDepth(g, {0.1, 0.2, -1}, {0.1, 0.2, 1}, 16.0), 40.0 * 0.01, 1e-6);
        const int levels = maxPyramidLevels(dims);
        const DustPyramid p(g, levels, k_budget);
        const GridDims top = p.level(levels - 1).dims();
        EXPECT_EQ(top.nx, 1);
        EXPECT_EQ(top.ny, 1);
        EXPECT_EQ(top.nz, 1);
        EXPECT_NEAR(dustContent(p.level(levels - 1)), dustContent(g), 1e-9 * dustContent(g));
        EXPECT_NE("(no error)", dustdome::testing::errorOf([&] { DustPyramid(g, levels + 1, k_budget); }));
        const StarIllumination light(p, {0.0, 0.0, 0.005}, k_budget);
        for (int l = 0; l < light.levelCount(); ++l) EXPECT_TRUE(finiteAndNonNegative(light.level(l))) << l;
    }
}

TEST(ExtremesVolumes, HugeValuesOverflowToOpaqueNeverToNaN) {
    // FLT_MAX per parsec: the pyramid's average must not overflow (it sums in double), and depths
    // to the star may be +∞ (opaque) but never NaN or negative.
    DustGrid g({8, 8, 8}, k_box, k_budget, "huge");
    for (float& v : g.values()) v = std::numeric_limits<float>::max();
    const DustPyramid p(g, 4, k_budget);
    for (int l = 0; l < 4; ++l)
        for (float v : p.level(l).values()) EXPECT_EQ(v, std::numeric_limits<float>::max()) << l;
    const StarIllumination light(p, {0.3, 0.1, 0.2}, k_budget);
    for (int l = 0; l < 4; ++l) EXPECT_TRUE(finiteAndNonNegative(light.level(l))) << l;
    // Depth grows monotonically with the dust: 1, 1e3, 1e6, 1e30 per pc → depths to a far voxel in
    // proportion (the sweep is linear in the dust), to float precision.
    double previous = 0.0, perUnit = 0.0;
    for (float sigma : {1.0f, 1e3f, 1e6f, 1e30f}) {
        DustGrid u({8, 8, 8}, k_box, k_budget, "uniform");
        for (float& v : u.values()) v = sigma;
        const DepthGrid d = computeStarDepth(u, {0.0, 0.0, 0.0}, k_budget);
        const double far = double(d.at(7, 7, 7));
        EXPECT_GT(far, previous);
        if (perUnit == 0.0) perUnit = far;
        EXPECT_NEAR(far / double(sigma), perUnit, 1e-5 * perUnit) << sigma;
        previous = far;
    }
}

TEST(ExtremesVolumes, NonFiniteAndNegativeInputIsRefused) {
    DustGrid g({4, 4, 4}, k_box, k_budget, "dust");
    EXPECT_EQ(dustdome::testing::errorOf([&] { validateDust(g, "mem"); }), "(no error)");
    g.at(0, 0, 0) = -0.0f;  // negative zero is zero: accepted
    EXPECT_EQ(dustdome::testing::errorOf([&] { validateDust(g, "mem"); }), "(no error)");
    g.at(1, 2, 3) = std::numeric_limits<float>::infinity();
    g.at(3, 3, 3) = std::nanf("");
    EXPECT_EQ(dustdome::testing::errorOf([&] { validateDust(g, "mem"); }),
              "mem: 2 voxels are NaN or infinite, the first at voxel (1, 2, 3)");
    DustGrid neg({4, 4, 4}, k_box, k_budget, "dust");
    neg.at(2, 0, 1) = -std::numeric_limits<float>::denorm_min();
    EXPECT_NE("(no error)", dustdome::testing::errorOf([&] { validateDust(neg, "mem"); }));
    EmissionGrid e({2, 2, 2}, k_box, k_budget, "emission");
    e.at(1, 1, 1) = {0.0f, -std::numeric_limits<float>::infinity(), 0.0f};
    EXPECT_NE("(no error)", dustdome::testing::errorOf([&] { validateEmission(e, "mem"); }));
}

TEST(ExtremesVolumes, DegenerateBoxesAndDimensionsAreRefused) {
    const double inf = std::numeric_limits<double>::infinity();
    for (const glm::dvec3 size : {glm::dvec3{0, 1, 1}, glm::dvec3{1, -1, 1}, glm::dvec3{1, 1, inf}, glm::dvec3{std::nan(""), 1, 1}})
        EXPECT_NE("(no error)", dustdome::testing::errorOf([&] { DustGrid({2, 2, 2}, {{0, 0, 0}, size}, k_budget, "b"); }));
    for (const GridDims d : {GridDims{0, 1, 1}, GridDims{1, -3, 1}})
        EXPECT_EQ(dustdome::testing::errorOf([&] { DustGrid(d, k_box, k_budget, "d"); }),
                  "volume 'd': dimensions " + d.str() + " must be positive");
    // Absurd sizes are refused by the memory budget, not by the kernel.
    EXPECT_NE("(no error)", dustdome::testing::errorOf([&] { DustGrid({65536, 65536, 65536}, k_box, k_budget, "big"); }));
}
