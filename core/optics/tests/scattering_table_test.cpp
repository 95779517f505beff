// The Monte-Carlo voxel scattering table: its walk against published slab results, the thin
// limit, energy conservation, the trends of paper 000 Fig. 4, extremes, determinism, lookups.
#include "dustdome/optics/scattering_table.h"
#include "dustdome/optics/photon_walk.h"
#include "dustdome/base/error.h"

#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <cmath>
#include <filesystem>
#include <numbers>

namespace dustdome::optics {
namespace {

constexpr double k_pi = std::numbers::pi;

ScatteringTableParams singleRow(double albedo, double g, double tau, int muBins,
                                std::uint64_t photons, std::uint64_t seed = 1) {
    ScatteringTableParams p;
    p.albedo = albedo;
    p.phase = std::make_shared<HenyeyGreenstein>(g);
    p.grid = {1, tau, tau, muBins};
    p.photons = photons;
    p.seed = seed;
    return p;
}

TEST(VoxelSphere, RadiusHasTheCubesVolume) {
    EXPECT_NEAR(4.0 / 3.0 * k_pi * std::pow(k_voxelSphereRadius, 3), 1.0, 1e-15);
    EXPECT_NEAR(k_voxelChord, 1.2407, 1e-4);  // DESIGN.md
}

// ---- the walk against plane-parallel slabs (van de Hulst; DISORT test problems) --------------

// A slab of optical (extinction) thickness tau in depth units, σ_ext = 1; photons enter at
// z = 0 with direction cosine mu0. The same walk (photon_walk.h) as the voxel table.
struct Slab {
    double tau;
    double* r;  // reflected: sum w, sum w²
    double* t;  // diffusely transmitted: sum w, sum w²
    bool outside(const detail::Vec3& p) const { return p.z < 0.0 || p.z > tau; }
    void exit(const detail::Vec3& d, double w) const {
        double* tally = d.z < 0.0 ? r : t;
        tally[0] += w;
        tally[1] += w * w;
    }
};

struct SlabResult {
    double r, rErr, t, tErr;
};

template <class Phase>
SlabResult simulateSlab(const Phase& phase, double albedo, double tau, double mu0, int photons,
                        std::uint64_t seed) {
    double r[2] = {0, 0}, t[2] = {0, 0};
    const Slab slab{tau, r, t};
    detail::Rng rng(seed);
    const detail::Vec3 d0{std::sqrt(1.0 - mu0 * mu0), 0.0, mu0};
    for (int i = 0; i < photons; ++i) {
        const double s = -std::log(rng.uniformOpenZero());  // σ_ext = 1
        const detail::Vec3 pos{s * d0.x, 0.0, s * d0.z};
        if (pos.z > tau) continue;  // direct transmission, not diffuse
        detail::walkPhoton(pos, d0, 1.0, albedo, 1.0, phase, slab, rng);
    }
    const double n = photons;
    auto err = [n](const double* s) {
        const double m = s[0] / n;
        return std::sqrt(std::max(0.0, s[1] / n - m * m) / n);
    };
    return {r[0] / n, err(r), t[0] / n, err(t)};
}

// Four standard errors: a deterministic seeded test that a correct walk fails with probability
// ~6e-5 per comparison.
constexpr double k_sigmas = 4.0;

TEST(SlabValidation, HenyeyGreensteinConservativeSlabs) {
    // DESIGN.md reference values: HG g = 0.75, a = 1, normal incidence.
    const HenyeyGreenstein hg(0.75);
    const SlabResult thin = simulateSlab(hg, 1.0, 1.0, 1.0, 200000, 1);
    EXPECT_NEAR(thin.r, 0.078742, k_sigmas * thin.rErr);
    EXPECT_NEAR(thin.t, 0.553379, k_sigmas * thin.tErr);
    const SlabResult thick = simulateSlab(hg, 1.0, 8.0, 1.0, 50000, 2);
    EXPECT_NEAR(thick.r, 0.506418, k_sigmas * thick.rErr);
    EXPECT_NEAR(thick.t, 0.493247, k_sigmas * thick.tErr);
    // The standard errors make these meaningful: ≤ 1% of the values.
    EXPECT_LT(k_sigmas * thin.rErr, 0.01 * 0.078742 * 4);
    EXPECT_LT(k_sigmas * thick.tErr, 0.01 * 0.493247 * 2);
}

TEST(SlabValidation, IsotropicThickSlabsAtGrazingIncidence) {
    const HenyeyGreenstein iso(0.0);
    // a = 0.2: the reflection depends on absorption being sampled with σ_ext (DESIGN.md); the
    // appendix's σ_sct free paths would give a very different R.
    const SlabResult absorbing = simulateSlab(iso, 0.2, 32.0, 0.1, 200000, 3);
    EXPECT_NEAR(absorbing.r, 0.082661, k_sigmas * absorbing.rErr);
    const SlabResult conservative = simulateSlab(iso, 1.0, 32.0, 0.1, 20000, 4);
    EXPECT_NEAR(conservative.r, 0.978453, k_sigmas * conservative.rErr);
    EXPECT_NEAR(conservative.t, 0.021548, k_sigmas * conservative.tErr);
}

TEST(SlabValidation, SemiInfiniteIsotropicPlaneAlbedo) {
    // r = 1 − H(1) sqrt(1 − a) (Chandrasekhar): a = 0.6: 0.15541, a = 0.9: 0.41495. A slab of
    // τ = 60 is semi-infinite for these albedos (diffusion length 1/sqrt(3(1 − a)) ≤ 1.9).
    const HenyeyGreenstein iso(0.0);
    const SlabResult a6 = simulateSlab(iso, 0.6, 60.0, 1.0, 200000, 5);
    EXPECT_NEAR(a6.r, 0.15541, k_sigmas * a6.rErr);
    const SlabResult a9 = simulateSlab(iso, 0.9, 60.0, 1.0, 100000, 6);
    EXPECT_NEAR(a9.r, 0.41495, k_sigmas * a9.rErr);
}

// ---- the voxel table ------------------------------------------------------------------------

// Single scattering, thin limit: S → τ p̄_k/(2π) with p̄_k the bin average of eq. 1 (DESIGN.md).
void expectThinLimit(double albedo, double g) {
    const double tau = 1e-4;
    const int bins = 8;
    // 12M photons: each scatters once (forced first interaction) into a multinomial over the 8
    // bins, so the relative standard error of bin k is sqrt((1 − f_k)/(N f_k)). The smallest f_k
    // of g = 0.6 is 0.037, giving 0.15%: 4σ = 0.6% < 1%, so the test can tell a
    // 1% error. The systematic departure from the thin limit is O(τ 2R/(l a)) ≈ 2e-4.
    const auto params = singleRow(albedo, g, tau, bins, 12000000, 7);
    const ScatteringTable table = computeScatteringTable(params);
    const HenyeyGreenstein hg(g);
    const TableGrid& grid = params.grid;
    for (int k = 0; k < bins; ++k) {
        // The bins are unequal (optics/table_mu.glsl): p̄_k over the bin's own edges.
        const double pbar = (hg.cdf(grid.muEdge(k + 1)) - hg.cdf(grid.muEdge(k))) / grid.muBinWidth(k);
        const double expected = tau * pbar / (2.0 * k_pi);
        const double s = table.value(0, k);
        const double relErr = table.standardError(0, k) / s;
        // The test's power: 1% wherever the bin holds f_k ≥ 2% of the photons. The forward bins
        // of the backscattering g = −0.5 are narrow (optics/table_mu.glsl refines towards μ = +1)
        // and hold f_k ≥ 0.16%: there 4σ ≤ 2.9%.
        const double f = pbar * grid.muBinWidth(k);
        EXPECT_LT(k_sigmas * relErr, f >= 0.02 ? 0.01 : 0.03) << "bin " << k << " f " << f;
        EXPECT_NEAR(s / expected, 1.0, k_sigmas * relErr + 3e-4)
            << "a=" << albedo << " g=" << g << " bin " << k;
    }
}

TEST(ScatteringTable, ThinLimitIsSingleScattering) {
    expectThinLimit(0.6, 0.6);
    expectThinLimit(1.0, -0.5);
}

TEST(ScatteringTable, ConservativeScatteringConservesEnergy) {
    // a = 1: nothing is absorbed, so every photon that interacts leaves with its weight
    // P = 1 − exp(−τ 2R/l) (the forced first interaction's; with a = 1 the weight never changes
    // and the roulette never plays). The scattered fraction is then exactly P: no Monte-Carlo
    // noise, only float rounding of the stored S (1e-7 relative per bin).
    for (double tau : {0.01, 1.0, 10.0, 100.0}) {
        for (double g : {-0.6, 0.0, 0.9}) {
            const auto params = singleRow(1.0, g, tau, 72, tau > 50 ? 2000 : 20000, 3);
            ScatteringTableStats stats;
            const ScatteringTable table = computeScatteringTable(params, &stats);
            EXPECT_NEAR(table.scatteredFraction(0), -std::expm1(-tau * k_voxelChord), 2e-6)
                << "tau=" << tau << " g=" << g;
            EXPECT_GE(stats.interactions, params.photons);  // every photon interacted
        }
    }
}

TEST(ScatteringTable, AbsorptionRemovesLight) {
    // a < 1: after its first interaction a photon carries at most a·P, and its weight only falls
    // from there (the roulette keeps the expectation), so the scattered fraction is below a·P;
    // at τ = 5 multiple scattering absorbs much more, so it is far below.
    const auto params = singleRow(0.6, 0.6, 5.0, 36, 20000, 4);
    const ScatteringTable table = computeScatteringTable(params);
    const double p = -std::expm1(-5.0 / 0.6 * k_voxelChord);
    EXPECT_LT(table.scatteredFraction(0), 0.5 * 0.6 * p);
    EXPECT_GT(table.scatteredFraction(0), 0.0);
}

// The sum over bins of a row and its standard error (quadrature: the bins of one photon are
// exclusive, so their covariances are negative and this overestimates the error, conservatively).
struct Sum {
    double value, err;
};
Sum sumBins(const ScatteringTable& t, int row, int from, int to) {
    double s = 0.0, e2 = 0.0;
    for (int k = from; k < to; ++k) {
        s += t.value(row, k);
        e2 += t.standardError(row, k) * t.standardError(row, k);
    }
    return {s, std::sqrt(e2)};
}

TEST(ScatteringTable, PaperFigure4Trends) {
    // a = g = 0.6 (paper 000 Fig. 4): the total scattered light first rises with τ, then falls;
    // thin dust scatters mostly forward, and at τ = 10 more light goes backward than forward.
    ScatteringTableParams p;
    p.grid = {41, 0.0, 10.0, 72};  // Δτ = 0.25
    p.photons = 20000;
    const ScatteringTable t = computeScatteringTable(p);
    const int last = p.grid.tauCount - 1;
    int peak = 1;
    for (int r = 1; r <= last; ++r) {
        if (t.scatteredFraction(r) > t.scatteredFraction(peak)) peak = r;
    }
    EXPECT_GT(peak, 1) << "rises first";
    EXPECT_LT(peak, last) << "then falls";
    const Sum first = sumBins(t, 1, 0, 72), top = sumBins(t, peak, 0, 72),
              end = sumBins(t, last, 0, 72);
    EXPECT_GT(top.value - first.value, k_sigmas * std::hypot(top.err, first.err));
    EXPECT_GT(top.value - end.value, k_sigmas * std::hypot(top.err, end.err));
    EXPECT_GT(t.scatteredFraction(peak), 0.3);  // about a third of the light at the peak (τ ≈ 1)

    const Sum thinBack = sumBins(t, 1, 0, 36), thinForward = sumBins(t, 1, 36, 72);
    EXPECT_GT(thinForward.value - thinBack.value,
              k_sigmas * std::hypot(thinForward.err, thinBack.err));
    const Sum back = sumBins(t, last, 0, 36), forward = sumBins(t, last, 36, 72);
    EXPECT_GT(back.value - forward.value, k_sigmas * std::hypot(back.err, forward.err));
    // And the extreme bins: straight back beats straight forward at τ = 10.
    EXPECT_GT(t.value(last, 0), t.value(last, 71));
}

TEST(ScatteringTable, FiniteAndNonNegativeOnExtremes) {
    // τ 0 to 1e3, a 0 to 1, g −0.999 to 0.999: computed rows and lookups, including beyond the
    // grid, are finite and ≥ 0.
    const double lookTaus[] = {0.0, 1e-12, 0.3, 9.99, 10.0, 11.0, 1e3, INFINITY, NAN, -1.0};
    const double lookMus[] = {-1.0, -0.99, 0.0, 0.5, 1.0, 2.0, NAN};
    for (double a : {0.0, 1e-6, 0.3, 1.0}) {
        for (double g : {-0.999, -0.5, 0.0, 0.5, 0.999}) {
            ScatteringTableParams p;
            p.albedo = a;
            p.phase = std::make_shared<HenyeyGreenstein>(g);
            p.grid = {6, 0.0, 10.0, 8};
            p.photons = 256;
            const ScatteringTable t = computeScatteringTable(p);
            for (float v : t.values()) ASSERT_TRUE(std::isfinite(v) && v >= 0.0f) << a << " " << g;
            for (double tau : lookTaus)
                for (double mu : lookMus) {
                    const double v = t.lookup(tau, mu);
                    ASSERT_TRUE(std::isfinite(v) && v >= 0.0) << a << " " << g << " " << tau;
                }
            // Rows computed directly at τ = 1e3.
            const ScatteringTable dense = computeScatteringTable(singleRow(a, g, 1e3, 8, 64));
            for (float v : dense.values())
                ASSERT_TRUE(std::isfinite(v) && v >= 0.0f) << a << " " << g;
        }
    }
}

TEST(ScatteringTable, ZeroAlbedoAndZeroDepthScatterNothing) {
    ScatteringTableParams p;
    p.albedo = 0.0;
    p.grid = {3, 0.0, 2.0, 8};
    p.photons = 100;
    const ScatteringTable black = computeScatteringTable(p);
    for (float v : black.values()) EXPECT_EQ(v, 0.0f);
    p.albedo = 0.6;
    const ScatteringTable t = computeScatteringTable(p);
    for (int k = 0; k < 8; ++k) EXPECT_EQ(t.value(0, k), 0.0f);  // τ = 0 row
}

TEST(ScatteringTable, DeterministicWhateverTheThreadCount) {
    ScatteringTableParams p;
    p.grid = {7, 0.0, 6.0, 18};
    p.photons = 40000;  // ten blocks of 4096 (the last partial) in two tasks of up to 8 blocks
    static_assert(k_photonsPerBlock == 4096 && k_blocksPerTask == 8);
    p.seed = 42;
    ScatteringTable ref;
    ScatteringTableStats refStats;
    for (int threads : {1, 2, 3, 8}) {
        tbb::task_arena arena(threads);
        ScatteringTableStats stats;
        const ScatteringTable t = arena.execute([&] { return computeScatteringTable(p, &stats); });
        if (threads == 1) {
            ref = t;
            refStats = stats;
            continue;
        }
        ASSERT_EQ(t.values().size(), ref.values().size());
        for (std::size_t i = 0; i < ref.values().size(); ++i) {
            ASSERT_EQ(t.values()[i], ref.values()[i]) << threads << " threads, entry " << i;
            ASSERT_EQ(t.standardErrors()[i], ref.standardErrors()[i]);
        }
        EXPECT_EQ(stats.interactions, refStats.interactions);
    }
    p.seed = 43;
    const ScatteringTable other = computeScatteringTable(p);
    EXPECT_NE(other.value(3, 17), ref.value(3, 17));
}

TEST(ScatteringTable, TabulatedHgGivesTheHgTable) {
    // The same phase function through the tabulated interface: equal within the Monte-Carlo
    // noise (4σ of the two independent-error estimate; they share random numbers, so this is
    // conservative).
    ScatteringTableParams hg;
    hg.grid = {3, 0.5, 8.0, 18};
    hg.photons = 40000;
    ScatteringTableParams tab = hg;
    tab.phase = std::make_shared<TabulatedPhaseFunction>(TabulatedPhaseFunction::load(
        std::filesystem::path(DUSTDOME_SOURCE_DIR) / "core/optics/tests/data/phase/hg_g0.6.txt"));
    EXPECT_NE(hg.cacheKey(), tab.cacheKey());
    const ScatteringTable a = computeScatteringTable(hg), b = computeScatteringTable(tab);
    for (int r = 0; r < 3; ++r)
        for (int k = 0; k < 18; ++k) {
            const double e = std::hypot(a.standardError(r, k), b.standardError(r, k));
            EXPECT_NEAR(a.value(r, k), b.value(r, k), k_sigmas * e + 1e-7) << r << " " << k;
        }
}

TEST(ScatteringTable, LookupInterpolatesAndExtendsSensibly) {
    ScatteringTableParams p;
    p.grid = {11, 0.0, 10.0, 12};
    p.photons = 4000;
    const ScatteringTable t = computeScatteringTable(p);
    const TableGrid& g = t.grid();
    // At grid points: the stored values.
    EXPECT_NEAR(t.lookup(g.tau(3), g.muCentre(5)), t.value(3, 5), 1e-9 * t.value(3, 5));
    // Midway (in τ, and in the table coordinate: the edge between bins 5 and 6): the mean of
    // the four neighbours.
    const double mid = t.lookup(0.5 * (g.tau(3) + g.tau(4)), g.muEdge(6));
    EXPECT_NEAR(mid, 0.25 * (t.value(3, 5) + t.value(3, 6) + t.value(4, 5) + t.value(4, 6)), 1e-7);
    // Beyond τ_max: the last row (an opaque voxel's scattering saturates).
    EXPECT_EQ(t.lookup(50.0, g.muCentre(2)), t.lookup(10.0, g.muCentre(2)));
    EXPECT_EQ(t.lookup(1e9, -1.0), t.value(10, 0));
    // Outer half-bins are flat; τ = 0 and NaN give 0.
    EXPECT_EQ(t.lookup(5.0, 1.0), t.lookup(5.0, tableMuAt(11.75 / 12.0)));
    EXPECT_EQ(t.lookup(5.0, -1.0), t.lookup(5.0, tableMuAt(0.25 / 12.0)));
    EXPECT_EQ(t.lookup(0.0, 0.3), 0.0);
    EXPECT_EQ(t.lookup(NAN, 0.3), 0.0);
    // Below τ_min > 0: proportional to τ (the thin limit).
    ScatteringTableParams q = p;
    q.grid = {5, 1.0, 5.0, 12};
    const ScatteringTable u = computeScatteringTable(q);
    EXPECT_NEAR(u.lookup(0.25, 0.1), 0.25 * u.lookup(1.0, 0.1), 1e-12);
}

TEST(ScatteringTableParams, InvalidInputsAreNamed) {
    auto message = [](auto mutate) {
        ScatteringTableParams p;
        mutate(p);
        try {
            p.validate();
        } catch (const Error& e) {
            return std::string(e.what());
        }
        return std::string("(no error)");
    };
    EXPECT_EQ(message([](auto& p) { p.albedo = 1.5; }), "albedo 1.5 must be between 0 and 1");
    EXPECT_EQ(message([](auto& p) { p.albedo = NAN; }), "albedo nan must be between 0 and 1");
    EXPECT_EQ(message([](auto& p) { p.photons = 0; }), "photon count must be at least 1");
    EXPECT_EQ(message([](auto& p) { p.grid.muBins = 0; }),
              "table grid: mu bins 0 must be between 1 and 100000");
    EXPECT_EQ(message([](auto& p) { p.grid.tauMax = 0.0; }),
              "table grid: tau max 0 must exceed tau min 0");
    EXPECT_EQ(message([](auto& p) { p.grid.tauMin = -1.0; }),
              "table grid: tau range [-1, 10] must be finite and non-negative");
    EXPECT_EQ(message([](auto&) {}), "(no error)");
}

TEST(ScatteringTableParams, CacheKeyCoversEveryInput) {
    const ScatteringTableParams base;
    const std::string k = base.cacheKey();
    auto differs = [&](auto mutate) {
        ScatteringTableParams p = base;
        mutate(p);
        return p.cacheKey() != k;
    };
    EXPECT_TRUE(differs([](auto& p) { p.albedo = 0.61; }));
    EXPECT_TRUE(differs([](auto& p) { p.phase = std::make_shared<HenyeyGreenstein>(0.6000001); }));
    EXPECT_TRUE(differs([](auto& p) { p.grid.tauCount = 999; }));
    EXPECT_TRUE(differs([](auto& p) { p.grid.tauMin = 0.01; }));
    EXPECT_TRUE(differs([](auto& p) { p.grid.tauMax = 20; }));
    EXPECT_TRUE(differs([](auto& p) { p.grid.muBins = 36; }));
    EXPECT_TRUE(differs([](auto& p) { p.photons = 1000; }));
    EXPECT_TRUE(differs([](auto& p) { p.seed = 2; }));
    EXPECT_NE(k.find("cache_code="), std::string::npos);
    EXPECT_NE(k.find("algorithm="), std::string::npos);
}

}  // namespace
}  // namespace dustdome::optics
