// The GPU's per-channel table on a uniform τ_V grid (channel_table.h) against the exact
// per-channel lookups it replaces: exact where S is linear, within the curvature bound of linear
// interpolation on a smooth table, and within the Monte-Carlo uncertainty on a real one. Its
// error measure (the extremes at the source's nodes) is checked at random points.
#include "dustdome/base/error.h"
#include "dustdome/optics/scattering_table.h"
#include "dustdome/render/channel_table.h"

#include "test_scenes.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

using namespace dustdome;
using namespace dustdome::render;

namespace {
const std::array<double, 3> k_ratios{0.748, 1.0, 1.324};  // R_V = 5 (RenderOptics' default)

// A table from a formula S(τ, μ), with a uniform standard error (1% of the largest value).
optics::ScatteringTable formulaTable(optics::TableGrid grid, double (*s)(double, double)) {
    std::vector<float> values, errors;
    for (int i = 0; i < grid.tauCount; ++i)
        for (int b = 0; b < grid.muBins; ++b) values.push_back(float(s(grid.tau(i), grid.muCentre(b))));
    const float largest = *std::max_element(values.begin(), values.end());
    errors.assign(values.size(), 0.01f * largest);
    return optics::ScatteringTable(grid, std::move(values), std::move(errors));
}

double largestValue(const optics::ScatteringTable& t) {
    double m = 0.0;
    for (float v : t.values()) m = std::max(m, double(v));
    return m;
}

// The largest |T_c − S(k_c τ_V)| over random (τ_V, μ, c), τ_V past the grid's end included.
double randomPointError(const ChannelTable& ct, const optics::ScatteringTable& t, std::uint32_t seed) {
    std::mt19937 rng(seed);
    const double top = (ct.rows - 1) * ct.step;
    std::uniform_real_distribution<double> tau(0.0, 1.1 * top), mu(-1.0, 1.0);
    double worst = 0.0;
    for (int n = 0; n < 200000; ++n) {
        const double tv = tau(rng), m = mu(rng);
        const int c = n % 3;
        worst = std::max(worst, std::abs(ct.lookup(tv, m, c) - t.lookup(k_ratios[std::size_t(c)] * tv, m)));
    }
    return worst;
}
}  // namespace

TEST(ChannelTable, IsExactWhereEveryChannelIsLinearInTau) {
    // S = τ (1 + 0.5 μ): linear in τ below every channel's last node (τ_V < τ_max / k_max), where
    // resampling changes nothing (3.7 is more than a grid step below 5 / 1.324); the μ interpolation is lookup's (constant in the outer half-bins).
    const auto t = formulaTable({.tauCount = 51, .tauMin = 0.0, .tauMax = 5.0, .muBins = 24},
                                [](double tau, double mu) { return tau * (1.0 + 0.5 * mu); });
    const ChannelTable ct = makeChannelTable(t, k_ratios, 16384);
    for (double tv : {0.0, 1e-6, 0.013, 0.5, 1.7, 3.7})
        for (double mu : {-1.0, -0.99, -0.3, 0.0, 0.41, 0.97, 1.0})
            for (int c = 0; c < 3; ++c) {
                const double exact = t.lookup(k_ratios[std::size_t(c)] * tv, mu);
                EXPECT_NEAR(ct.lookup(tv, mu, c), exact, 1e-6 * (exact + 1e-6)) << tv << " " << mu << " " << c;
            }
    EXPECT_EQ(ct.lookup(-1.0, 0.0, 0), 0.0);
    EXPECT_EQ(ct.lookup(std::nan(""), 0.0, 0), 0.0);
}

TEST(ChannelTable, SmoothTableErrorIsWithinTheInterpolationBound) {
    // S = τ e^{−τ} (1 + 0.5 μ), |∂²S/∂τ²| ≤ 3. Linear interpolation of the source (nodes h apart)
    // has a slope change of at most 3 h at a node; a grid cell of width δ (in that channel's τ)
    // holding the node misses it by at most δ/4 times that: δ h · 3/4, δ = k_max · step.
    const optics::TableGrid grid{.tauCount = 101, .tauMin = 0.0, .tauMax = 10.0, .muBins = 36};
    const auto t = formulaTable(grid, [](double tau, double mu) { return tau * std::exp(-tau) * (1.0 + 0.5 * mu); });
    const double h = 0.1;
    for (int subdivision : {1, 4, 16}) {
        const ChannelTable ct = makeChannelTable(t, k_ratios, 16384, subdivision);
        const double bound = k_ratios[2] * ct.step * h * 3.0 / 4.0 + 1e-6 * largestValue(t);
        EXPECT_LE(ct.maxError * largestValue(t), bound) << subdivision;
        EXPECT_GT(ct.maxError, 0.0) << subdivision;
        // The error found at the nodes is the largest anywhere.
        EXPECT_LE(randomPointError(ct, t, 3), ct.maxError * largestValue(t) * (1.0 + 1e-6) + 1e-7) << subdivision;
    }
    // Finer grids: the error falls as the step (h δ).
    const double e1 = makeChannelTable(t, k_ratios, 16384, 1).maxError;
    const double e16 = makeChannelTable(t, k_ratios, 16384, 16).maxError;
    EXPECT_LT(e16, e1 / 8.0);
}

TEST(ChannelTable, MonteCarloTableIsResampledWithinItsStatisticalUncertainty) {
    // A real table's kinks between rows are mostly its noise; the default grid resamples it within
    // about one standard error of each entry (a change smaller than the table's own uncertainty,
    // so indistinguishable from another seed's table), and the measure holds at random points.
    const optics::ScatteringTable& t = render::testing::testTable(0.6, 0.6, 10.0, 40000);
    const ChannelTable ct = makeChannelTable(t, k_ratios, 16384);
    EXPECT_EQ(ct.muBins, t.grid().muBins);
    EXPECT_GT(ct.maxErrorInStandardErrors, 0.0);
    EXPECT_LT(ct.maxErrorInStandardErrors, 2.0);
    EXPECT_LE(randomPointError(ct, t, 5), ct.maxError * largestValue(t) * (1.0 + 1e-6) + 1e-7);
    // The grid reaches past every channel's last node, where all are saturated (the last row).
    EXPECT_GE((ct.rows - 1) * ct.step * k_ratios[0], t.grid().tauMax * (1.0 - 1e-12));
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(ct.lookup(1e3, 0.9, c), t.lookup(1e4, 0.9), 1e-7);
}

TEST(ChannelTable, RowCapCoarsensTheGridAndTheErrorIsStillMeasured) {
    const optics::ScatteringTable& t = render::testing::testTable(0.6, 0.6, 10.0, 40000);
    const ChannelTable fine = makeChannelTable(t, k_ratios, 16384);
    const ChannelTable capped = makeChannelTable(t, k_ratios, 64);
    EXPECT_EQ(capped.rows, 64);
    EXPECT_GT(fine.rows, 64);
    EXPECT_GT(capped.maxError, fine.maxError);
    EXPECT_LE(randomPointError(capped, t, 9), capped.maxError * largestValue(t) * (1.0 + 1e-6) + 1e-7);
}

TEST(ChannelTable, ThinLimitBelowTauMinAndOneRowTables) {
    // τ_min > 0: lookup is S(τ_min) τ / τ_min below it, a kink at τ_min / k_c; a one-row table is
    // that line up to τ_min and constant beyond.
    for (int rows : {1, 11}) {
        const optics::TableGrid grid{.tauCount = rows, .tauMin = 0.5, .tauMax = rows == 1 ? 0.5 : 3.0, .muBins = 8};
        const auto t = formulaTable(grid, [](double tau, double mu) { return (0.2 + tau) * (1.5 + mu); });
        const ChannelTable ct = makeChannelTable(t, k_ratios, 16384);
        EXPECT_LE(randomPointError(ct, t, 11), ct.maxError * largestValue(t) * (1.0 + 1e-6) + 1e-7) << rows;
        EXPECT_LT(ct.maxError, 0.01) << rows;
        for (int c = 0; c < 3; ++c)
            EXPECT_NEAR(ct.lookup(100.0, 0.2, c), t.lookup(100.0, 0.2), 1e-6) << rows;  // saturated
    }
}

TEST(ChannelTable, BadArgumentsAreRefused) {
    const optics::ScatteringTable& t = render::testing::testTable(0.6, 0.6, 10.0, 40000);
    EXPECT_THROW(makeChannelTable(t, {0.748, 0.0, 1.3}, 16384), Error);
    EXPECT_THROW(makeChannelTable(t, {0.748, std::nan(""), 1.3}, 16384), Error);
    EXPECT_THROW(makeChannelTable(t, k_ratios, 1), Error);
}
