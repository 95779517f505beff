// Extremes: optics (issue 10 item 4). Phase functions at g → ±1, tables at albedo 0 and 1, τ 0 and
// huge, lookups beyond every edge; finite everywhere and monotone where the physics says so.
// (core/optics/tests covers normalization, sampling statistics and the table's own extremes at
// its grid; these go beyond the grid and to the limits.)
#include "dustdome/optics/extinction.h"
#include "dustdome/optics/phase_function.h"
#include "dustdome/optics/scattering_table.h"
#include "dustdome/testing/error_of.h"

#include "extremes_scenes.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

using namespace dustdome;

TEST(ExtremesOptics, HenyeyGreensteinNearPlusMinusOneStaysFiniteAndNormalized) {
    // |g| up to 1 − 1e-9: the pdf peaks at (1+g)/(2(1−g)²) ~ 1e18 yet the cdf still runs from 0
    // to 1 and the sampler stays in [−1, 1] for ξ at both ends.
    const double inf = std::numeric_limits<double>::infinity();
    for (double g : {1 - 1e-6, 0.999, -0.999, -1 + 1e-6, 1e-300, -1e-300, 0.0}) {
        const optics::HenyeyGreenstein hg(g);
        SCOPED_TRACE(g);
        for (double mu : {-1.0, -0.5, 0.0, 0.5, 1.0}) {
            EXPECT_TRUE(std::isfinite(hg.pdf(mu)));
            EXPECT_GE(hg.pdf(mu), 0.0);
        }
        EXPECT_NEAR(hg.cdf(-1.0), 0.0, 1e-12);
        EXPECT_NEAR(hg.cdf(1.0), 1.0, 1e-9);
        double previous = -inf;
        for (double xi : {0.0, 1e-300, 1e-12, 0.25, 0.5, 0.75, 1 - 1e-12, std::nextafter(1.0, 0.0)}) {
            const double mu = hg.sample(xi);
            EXPECT_TRUE(mu >= -1.0 && mu <= 1.0) << xi << " " << mu;
            EXPECT_GE(mu, previous) << "the inverse CDF is monotone";
            previous = mu;
        }
        // The pdf is monotone in μ: increasing for g > 0, decreasing for g < 0.
        if (std::abs(g) > 1e-3)
            for (double mu = -1.0; mu < 0.99; mu += 0.1) {
                if (g > 0) {
                    EXPECT_LE(hg.pdf(mu), hg.pdf(mu + 0.1));
                } else {
                    EXPECT_GE(hg.pdf(mu), hg.pdf(mu + 0.1));
                }
            }
    }
    // Beyond the limits: |g| ≥ 1, NaN and ±∞ are refused (|g| = 1 is a delta function).
    for (double g : {1.0, -1.0, 1.5, inf, -inf, std::nan("")})
        EXPECT_NE("(no error)", dustdome::testing::errorOf([&] { optics::HenyeyGreenstein h(g); })) << g;
    // μ outside [−1, 1] has zero density.
    const optics::HenyeyGreenstein hg(0.6);
    EXPECT_EQ(hg.pdf(1.5), 0.0);
    EXPECT_EQ(hg.pdf(-1.0 - 1e-9), 0.0);
}

TEST(ExtremesOptics, HenyeyGreensteinPdfIsFiniteAtGWithinAnUlpOfOne) {
    // Regression test (a bug this suite found, since fixed): the HG constructor accepts any |g| < 1, but pdf() forms
    // 1 + g² − 2gμ by subtraction (core/optics/src/phase_function.cpp:41), which cancels to 0 or
    // below for |g| ≥ 1 − 1e-8 at μ = ±1 and returns +∞ or NaN. (1 − g)² + 2g(1 − μ) is exact
    // there. The true value at g = 1 − 1e-9, μ = 1 is (1 + g)/(2(1 − g)²) ≈ 1e18.
    for (double g : {1 - 1e-9, -1 + 1e-9}) {
        const optics::HenyeyGreenstein hg(g);
        const double mu = g > 0 ? 1.0 : -1.0;
        EXPECT_TRUE(std::isfinite(hg.pdf(mu))) << g << ": " << hg.pdf(mu);
        EXPECT_NEAR(hg.pdf(mu), (1 + std::abs(g)) / (2 * (1 - std::abs(g)) * (1 - std::abs(g))), 1e-3 * 1e18) << g;
    }
}

TEST(ExtremesOptics, TableLookupsBeyondTheGridAreFiniteAndMonotoneInTau) {
    // Thin part: S ∝ τ (the table's documented extension), so S(τ) never decreases towards 0;
    // beyond τ_max it saturates at the last row. NaN, ±∞, negative τ give 0 or the last row; μ is
    // clamped.
    const optics::ScatteringTable& t = accuracy::testing::table(0.6, 0.6, 10.0);
    const double inf = std::numeric_limits<double>::infinity();
    for (double mu : {-1.0, 0.0, 1.0, -5.0, 5.0, inf, -inf}) {
        SCOPED_TRACE(mu);
        EXPECT_EQ(t.lookup(0.0, mu), 0.0);
        EXPECT_EQ(t.lookup(-1.0, mu), 0.0);
        EXPECT_EQ(t.lookup(std::nan(""), mu), 0.0);
        EXPECT_EQ(t.lookup(-inf, mu), 0.0);
        const double last = t.lookup(10.0, mu);
        for (double tau : {10.5, 1e4, 1e30, std::numeric_limits<double>::max(), inf}) {
            EXPECT_TRUE(std::isfinite(t.lookup(tau, mu))) << tau;
            EXPECT_EQ(t.lookup(tau, mu), last) << tau;
        }
        // Thin limit: linear in τ below the first non-zero row (τ_1 = 0.25 here).
        const double a = t.lookup(1e-3, mu), b = t.lookup(2e-3, mu);
        EXPECT_NEAR(b, 2 * a, 1e-12 * std::abs(b) + 1e-300);
        EXPECT_GE(t.lookup(1e-300, mu), 0.0);
    }
    // A NaN μ must not poison the result (clamped or zero, never NaN).
    EXPECT_TRUE(std::isfinite(t.lookup(1.0, std::nan(""))));
}

TEST(ExtremesOptics, AlbedoZeroScattersNothingAlbedoOneConservesInTheSaturatedRow) {
    // a = 0: every S is 0 at every τ, in and beyond the grid. a = 1: the scattered fraction rises
    // with τ towards 1 (a dense voxel returns all the light that entered it) and never exceeds it.
    const optics::ScatteringTable& black = accuracy::testing::table(0.0, 0.6, 10.0);
    for (double tau : {0.0, 0.1, 5.0, 10.0, 1e6})
        for (double mu : {-1.0, 0.0, 1.0}) EXPECT_EQ(black.lookup(tau, mu), 0.0);
    const optics::ScatteringTable& white = accuracy::testing::table(1.0, 0.6, 50.0);
    double previous = 0.0;
    for (int row = 0; row < white.grid().tauCount; ++row) {
        const double f = white.scatteredFraction(row);
        EXPECT_LE(f, 1.0 + 0.03) << row;  // 8000 photons per row: ~1% noise at most, 3σ
        EXPECT_GE(f, previous - 0.03) << row;
        previous = std::max(previous, f);
    }
    EXPECT_GT(white.scatteredFraction(white.grid().tauCount - 1), 0.9);
}

TEST(ExtremesOptics, ExtinctionRatiosAtTheLimitsOfRv) {
    // At R_V = 2 and 6 (the accepted ends) and just beyond: finite, blue extinguished most, and
    // the ratios move towards grey as R_V grows (larger grains).
    const optics::Rgb lo = optics::channelExtinctionRatios(optics::k_minRv);
    const optics::Rgb hi = optics::channelExtinctionRatios(optics::k_maxRv);
    for (const optics::Rgb& k : {lo, hi}) {
        EXPECT_TRUE(std::isfinite(k.r) && std::isfinite(k.b));
        EXPECT_GT(k.b, k.g);
        EXPECT_GT(k.g, k.r);
        EXPECT_GT(k.r, 0.0);
    }
    EXPECT_GT(lo.b, hi.b);
    EXPECT_LT(lo.r, hi.r);
    for (double rv : {optics::k_minRv - 1e-9, optics::k_maxRv + 1e-9, std::nan(""), 0.0, -3.1,
                      std::numeric_limits<double>::infinity()})
        EXPECT_NE("(no error)", dustdome::testing::errorOf([&] { optics::channelExtinctionRatios(rv); })) << rv;
    // Far outside the laws' wavelength range the nearest end is used: finite.
    for (double um : {1e-6, 0.01, 100.0, 1e6}) EXPECT_TRUE(std::isfinite(optics::extinctionRatio(um, 3.1))) << um;
}
