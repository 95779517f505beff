// Phase functions: normalization, mean cosine, CDF, the inverse-CDF sampler (chi-square), the
// small-g branch, the tabulated phase function and its file errors.
#include "dustdome/optics/phase_function.h"
#include "dustdome/optics/photon_walk.h"
#include "dustdome/base/error.h"
#include "statistics.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>

namespace dustdome::optics {
namespace {

using testing::chiSquare;
using testing::chiSquareCritical;
using testing::k_z1e4;

const std::filesystem::path k_data =
    std::filesystem::path(DUSTDOME_SOURCE_DIR) / "core/optics/tests/data/phase";

// Composite Simpson on geometrically graded pieces of [a, b], with breakpoints at ±(1 − 10^−k),
// k = 1..10: the forward peak of HG at g = 0.999 is only (1 − g)²/2g ≈ 5e-7 wide in μ, which a
// uniform grid would miss; 2000 intervals per piece resolve every scale down to 1e-10.
double integrate(const std::function<double(double)>& f, double a = -1.0, double b = 1.0) {
    std::vector<double> cuts{-1.0, 1.0};
    for (int k = 1; k <= 10; ++k) {
        cuts.push_back(-1.0 + std::pow(10.0, -k));
        cuts.push_back(1.0 - std::pow(10.0, -k));
    }
    cuts.push_back(0.0);
    std::sort(cuts.begin(), cuts.end());
    double total = 0.0;
    for (std::size_t i = 0; i + 1 < cuts.size(); ++i) {
        const double lo = std::max(a, cuts[i]), hi = std::min(b, cuts[i + 1]);
        if (!(hi > lo)) continue;
        const int n = 2000;
        const double h = (hi - lo) / n;
        double s = f(lo) + f(hi);
        for (int j = 1; j < n; ++j) s += (j % 2 ? 4.0 : 2.0) * f(lo + j * h);
        total += s * h / 3.0;
    }
    return total;
}

const double k_gs[] = {-0.999, -0.9, -0.6, -0.3, -1e-5, 0.0, 1e-7, 1e-4, 0.3, 0.6, 0.9, 0.999};

TEST(HenyeyGreenstein, NormalizedOverMu) {
    for (double g : k_gs) {
        const HenyeyGreenstein hg(g);
        EXPECT_NEAR(integrate([&](double mu) { return hg.pdf(mu); }), 1.0, 1e-8) << "g=" << g;
    }
}

TEST(HenyeyGreenstein, MeanCosineIsG) {
    for (double g : k_gs) {
        const HenyeyGreenstein hg(g);
        EXPECT_NEAR(integrate([&](double mu) { return mu * hg.pdf(mu); }), g, 1e-8) << "g=" << g;
        EXPECT_EQ(hg.meanCosine(), g);
    }
}

TEST(HenyeyGreenstein, MatchesEquationOne) {
    // Paper 000 eq. 1 at a few points, by hand: g = 0.6, μ = 0: 0.64/(2·1.36^1.5).
    EXPECT_NEAR(HenyeyGreenstein(0.6).pdf(0.0), 0.64 / (2.0 * std::pow(1.36, 1.5)), 1e-15);
    EXPECT_NEAR(HenyeyGreenstein(0.6).pdf(1.0), 0.64 / (2.0 * std::pow(0.16, 1.5)), 1e-12);
    EXPECT_NEAR(HenyeyGreenstein(-0.6).pdf(-1.0), 0.64 / (2.0 * std::pow(0.16, 1.5)), 1e-12);
    EXPECT_DOUBLE_EQ(HenyeyGreenstein(0.0).pdf(0.3), 0.5);
    EXPECT_EQ(HenyeyGreenstein(0.6).pdf(1.5), 0.0);
}

TEST(HenyeyGreenstein, CdfIsTheIntegralOfThePdf) {
    for (double g : k_gs) {
        const HenyeyGreenstein hg(g);
        for (double mu : {-0.999, -0.5, 0.0, 0.4, 0.9, 0.9999}) {
            const double numeric = integrate([&](double m) { return hg.pdf(m); }, -1.0, mu);
            EXPECT_NEAR(hg.cdf(mu), numeric, 1e-8) << "g=" << g << " mu=" << mu;
        }
        EXPECT_EQ(hg.cdf(-1.0), 0.0);
        EXPECT_EQ(hg.cdf(1.0), 1.0);
    }
}

TEST(HenyeyGreenstein, SamplerInvertsTheCdf) {
    for (double g : k_gs) {
        const HenyeyGreenstein hg(g);
        // DESIGN.md: ξ = 0 gives μ = −1 (to rounding: 1e-16/g in the closed form).
        EXPECT_NEAR(hg.sample(0.0), -1.0, 1e-11) << g;
        EXPECT_NEAR(hg.sample(1.0 - 0x1.0p-53), 1.0, 1e-6) << g;
        double previous = -1.0;
        for (int i = 1; i < 1000; ++i) {
            const double xi = i / 1000.0;
            const double mu = hg.sample(xi);
            EXPECT_GE(mu, previous) << "monotonic, g=" << g;
            previous = mu;
            // cdf(sample(ξ)) = ξ. Near |g| = 1 the CDF is steep (dF/dμ up to ~1e3), so rounding
            // in μ (1e-16) shows as ~1e-13 in ξ; the small-g branch is first order (~g² = 1e-8).
            EXPECT_NEAR(hg.cdf(mu), xi, 2e-8) << "g=" << g << " xi=" << xi;
        }
    }
}

TEST(HenyeyGreenstein, SmallGBranchIsAccurateAndContinuous) {
    // At g = 1e-10 the closed form loses ~6 digits to cancellation (1e-16/g); the branch must
    // give 2ξ − 1 to within O(g).
    const HenyeyGreenstein tiny(1e-10);
    for (double xi : {0.0, 0.1, 0.37, 0.5, 0.9, 0.999}) {
        EXPECT_NEAR(tiny.sample(xi), 2.0 * xi - 1.0, 1e-9) << xi;
        EXPECT_NEAR(tiny.cdf(2.0 * xi - 1.0), xi, 1e-9) << xi;
    }
    // The exact inverse at g = 1e-10, to first order: μ = s + (3g/2)(1 − s²).
    EXPECT_NEAR(tiny.sample(0.5), 1.5e-10, 1e-15);
    // Either side of the threshold the two forms agree to O(g²) = 1e-8.
    const HenyeyGreenstein below(HenyeyGreenstein::k_smallG * (1 - 1e-9));
    const HenyeyGreenstein above(HenyeyGreenstein::k_smallG * (1 + 1e-9));
    for (double xi : {0.01, 0.25, 0.5, 0.75, 0.99}) {
        EXPECT_NEAR(below.sample(xi), above.sample(xi), 2e-8) << xi;
        EXPECT_NEAR(below.cdf(2 * xi - 1), above.cdf(2 * xi - 1), 2e-8) << xi;
    }
    const HenyeyGreenstein zero(0.0);
    EXPECT_EQ(zero.sample(0.25), -0.5);  // isotropic
}

TEST(HenyeyGreenstein, RejectsDegenerateG) {
    for (double g : {1.0, -1.0, 1.5, std::nan("")}) EXPECT_THROW(HenyeyGreenstein{g}, Error) << g;
    try {
        HenyeyGreenstein bad(1.0);
    } catch (const Error& e) {
        EXPECT_STREQ(e.what(),
                     "anisotropy g 1 must be strictly between -1 and 1 (|g| = 1 is a delta "
                     "function)");
    }
}

// Draws n samples and bins them in nBins equal μ bins.
template <class Sample>
std::vector<double> histogram(Sample sample, int n, int nBins, std::uint64_t seed) {
    detail::Rng rng(seed);
    std::vector<double> counts(std::size_t(nBins), 0.0);
    for (int i = 0; i < n; ++i) {
        const double mu = sample(rng.uniform());
        const int k = std::min(nBins - 1, int((mu + 1.0) * 0.5 * nBins));
        counts[std::size_t(k)] += 1.0;
    }
    return counts;
}

TEST(HenyeyGreenstein, SamplesMatchThePdfChiSquare) {
    // 40 equal μ bins, 400 000 samples; expected bin probabilities from the CDF (tested against
    // the numerical integral of eq. 1 above). Every expected count is ≥ 20 (the smallest, g = 0.9
    // backward, is 400 000 · 0.05 · p(−1) ≈ 400 000 · 0.05 · 0.0145 ≈ 290).
    const int n = 400000, bins = 40;
    std::uint64_t seed = 11;
    for (double g : {-0.9, -0.3, 0.0, 5e-5, 0.6, 0.9}) {
        const HenyeyGreenstein hg(g);
        const auto counts = histogram([&](double xi) { return hg.sample(xi); }, n, bins, seed++);
        std::vector<double> prob;
        for (int k = 0; k < bins; ++k)
            prob.push_back(hg.cdf(-1.0 + 2.0 * (k + 1) / bins) - hg.cdf(-1.0 + 2.0 * k / bins));
        const double chi2 = chiSquare(counts, prob, n);
        EXPECT_LT(chi2, chiSquareCritical(bins - 1, k_z1e4)) << "g=" << g;
    }
}

TEST(HenyeyGreenstein, SamplerDetectsAWrongDistribution) {
    // The chi-square test has power: HG 0.6 samples against the HG 0.58 pdf fail it.
    const HenyeyGreenstein hg(0.6), other(0.58);
    const int n = 400000, bins = 40;
    const auto counts = histogram([&](double xi) { return hg.sample(xi); }, n, bins, 5);
    std::vector<double> prob;
    for (int k = 0; k < bins; ++k)
        prob.push_back(other.cdf(-1.0 + 2.0 * (k + 1) / bins) - other.cdf(-1.0 + 2.0 * k / bins));
    EXPECT_GT(chiSquare(counts, prob, n), chiSquareCritical(bins - 1, k_z1e4));
}

TEST(ScatterDirection, CosineFollowsThePhaseFunctionAndAzimuthIsUniform) {
    // For a fixed incoming direction, the cosine to it must be HG-distributed (chi-square) and
    // the azimuth about it uniform (chi-square over 36 sectors).
    const HenyeyGreenstein hg(0.7);
    const detail::Vec3 incoming[] = {
        {0.0, 0.0, 1.0},
        {0.0, 0.0, -1.0},
        {0.6, 0.0, 0.8},
        {0.48, -0.6, -0.64},
        {1.0, 0.0, 0.0},
        // within 1e-8 of the axis, where the appendix's axis-aligned shortcut would be used
        {1e-4, 0.0, std::sqrt(1.0 - 1e-8)}};
    detail::Rng rng(3);
    for (const auto& d : incoming) {
        const int n = 200000, muBins = 40, phiBins = 36;
        std::vector<double> muCounts(muBins, 0.0), phiCounts(phiBins, 0.0);
        // An orthonormal frame (e1, e2, d) to measure the azimuth in.
        const detail::Vec3 a = std::fabs(d.x) < 0.9 ? detail::Vec3{1, 0, 0} : detail::Vec3{0, 1, 0};
        detail::Vec3 e1{a.y * d.z - a.z * d.y, a.z * d.x - a.x * d.z, a.x * d.y - a.y * d.x};
        const double l = std::sqrt(e1.x * e1.x + e1.y * e1.y + e1.z * e1.z);
        e1 = {e1.x / l, e1.y / l, e1.z / l};
        const detail::Vec3 e2{d.y * e1.z - d.z * e1.y, d.z * e1.x - d.x * e1.z,
                              d.x * e1.y - d.y * e1.x};
        for (int i = 0; i < n; ++i) {
            const detail::Vec3 o = detail::scatterDirection(d, hg.sample(rng.uniform()), rng);
            const double norm = std::sqrt(o.x * o.x + o.y * o.y + o.z * o.z);
            ASSERT_NEAR(norm, 1.0, 1e-12);
            const double mu = o.x * d.x + o.y * d.y + o.z * d.z;
            muCounts[std::size_t(std::min(muBins - 1, int((mu + 1) * 0.5 * muBins)))] += 1;
            const double phi = std::atan2(o.x * e2.x + o.y * e2.y + o.z * e2.z,
                                          o.x * e1.x + o.y * e1.y + o.z * e1.z);
            const int k = std::min(phiBins - 1, int((phi + M_PI) / (2 * M_PI) * phiBins));
            phiCounts[std::size_t(k)] += 1;
        }
        std::vector<double> muProb, phiProb(phiBins, 1.0 / phiBins);
        for (int k = 0; k < muBins; ++k)
            muProb.push_back(hg.cdf(-1.0 + 2.0 * (k + 1) / muBins) -
                             hg.cdf(-1.0 + 2.0 * k / muBins));
        EXPECT_LT(chiSquare(muCounts, muProb, n), chiSquareCritical(muBins - 1, k_z1e4))
            << d.x << "," << d.y << "," << d.z;
        EXPECT_LT(chiSquare(phiCounts, phiProb, n), chiSquareCritical(phiBins - 1, k_z1e4))
            << d.x << "," << d.y << "," << d.z;
    }
}

// ---- tabulated ------------------------------------------------------------------------------

TEST(TabulatedPhaseFunction, NormalizesOnLoad) {
    // p = 7 (1 + μ²): any scale is accepted and normalized, linear between samples.
    std::vector<double> mu, p;
    for (int i = 0; i <= 400; ++i) {
        mu.push_back(i == 400 ? 1.0 : -1.0 + i / 200.0);
        p.push_back(7.0 * (1.0 + mu.back() * mu.back()));
    }
    const TabulatedPhaseFunction t(mu, p);
    // The trapezoid rule over the samples is the exact integral of the piecewise-linear pdf.
    double integral = 0.0;
    for (std::size_t i = 1; i < mu.size(); ++i)
        integral += 0.5 * (t.pdf(mu[i]) + t.pdf(mu[i - 1])) * (mu[i] - mu[i - 1]);
    EXPECT_NEAR(integral, 1.0, 1e-12);
    EXPECT_NEAR(integrate([&](double m) { return t.pdf(m); }), 1.0, 1e-7);
    // Rayleigh-like (3/8)(1 + μ²): the linear interpolation error of μ² at h = 0.005 is h²/8.
    EXPECT_NEAR(t.pdf(0.3), 0.375 * 1.09, 1e-5);
    EXPECT_NEAR(t.meanCosine(), 0.0, 1e-12);  // symmetric
    EXPECT_EQ(t.cdf(-1.0), 0.0);
    EXPECT_EQ(t.cdf(1.0), 1.0);
}

TEST(TabulatedPhaseFunction, SamplesMatchAnIndependentPdfChiSquare) {
    // Rayleigh phase function (3/8)(1 + μ²) tabulated on 401 points; expected bin probabilities
    // from its exact CDF (3/8)(μ + μ³/3 + 4/3), independent of the implementation. The
    // tabulation error (~1e-6 per bin) is far below the test's resolution (1/sqrt(n per bin)).
    std::vector<double> mu, p;
    for (int i = 0; i <= 400; ++i) {
        mu.push_back(i == 400 ? 1.0 : -1.0 + i / 200.0);
        p.push_back(1.0 + mu.back() * mu.back());
    }
    const TabulatedPhaseFunction t(mu, p);
    const int n = 400000, bins = 40;
    const auto counts = histogram([&](double xi) { return t.sample(xi); }, n, bins, 17);
    auto F = [](double m) { return 0.375 * (m + m * m * m / 3.0 + 4.0 / 3.0); };
    std::vector<double> prob;
    for (int k = 0; k < bins; ++k)
        prob.push_back(F(-1.0 + 2.0 * (k + 1) / bins) - F(-1.0 + 2.0 * k / bins));
    EXPECT_LT(chiSquare(counts, prob, n), chiSquareCritical(bins - 1, k_z1e4));
}

TEST(TabulatedPhaseFunction, SamplerInvertsTheCdfExactly) {
    const TabulatedPhaseFunction t({-1.0, -0.2, 0.5, 1.0}, {0.0, 2.0, 1.0, 6.0});
    for (int i = 0; i <= 1000; ++i) {
        const double xi = std::min(i / 1000.0, 1.0 - 1e-16);
        EXPECT_NEAR(t.cdf(t.sample(xi)), xi, 1e-12) << xi;
    }
    EXPECT_EQ(t.sample(0.0), -1.0);
}

TEST(TabulatedPhaseFunction, FromAnHgFileMatchesHg) {
    const TabulatedPhaseFunction t = TabulatedPhaseFunction::load(k_data / "hg_g0.6.txt");
    const HenyeyGreenstein hg(0.6);
    EXPECT_NEAR(t.meanCosine(), 0.6, 1e-4);  // 2001 samples; interpolation error ~1e-5
    for (double mu : {-1.0, -0.5, 0.0, 0.5, 0.9, 1.0})
        EXPECT_NEAR(t.pdf(mu) / hg.pdf(mu), 1.0, 2e-3) << mu;
    for (double xi : {0.01, 0.3, 0.6, 0.95}) EXPECT_NEAR(t.sample(xi), hg.sample(xi), 2e-4) << xi;
    EXPECT_EQ(t.cacheKey().rfind("tabulated:", 0), 0u);
    EXPECT_NE(t.cacheKey(), TabulatedPhaseFunction({-1.0, 1.0}, {1.0, 1.0}).cacheKey());
}

struct BadFile {
    const char* name;
    const char* message;  // after "<path>:"
};

TEST(TabulatedPhaseFunction, BadFilesNameTheLineAndTheProblem) {
    const BadFile cases[] = {
        {"not_a_number.txt", "4:5: error: expected a number for p, got 'abc'"},
        {"one_column.txt", "3:6: error: expected a number for p (two columns: mu p)"},
        {"three_columns.txt", "2:9: error: unexpected third column (two columns: mu p)"},
        {"not_increasing.txt", "4:1: error: mu 0.2 does not increase (previous line 3 has 0.5)"},
        {"mu_out_of_range.txt", "3:1: error: mu 1.5 is outside [-1, 1]"},
        {"negative_p.txt", "3:4: error: p -0.1 must be finite and non-negative"},
        {"missing_start.txt", "2:1: error: the first mu must be exactly -1, got -0.9"},
        {"missing_end.txt", "4:1: error: the last mu must be exactly 1, got 0.9"},
        {"empty.txt", "error: needs at least 2 samples (mu = -1 and mu = +1), got 0"},
        {"all_zero.txt", "error: p is zero everywhere"},
    };
    for (const BadFile& c : cases) {
        const std::filesystem::path path = k_data / "bad" / c.name;
        ASSERT_TRUE(std::filesystem::exists(path)) << path;
        try {
            TabulatedPhaseFunction::load(path);
            ADD_FAILURE() << c.name << " loaded";
        } catch (const InputError& e) {
            const std::string sep = std::string(c.message).rfind("error:", 0) == 0 ? ": " : ":";
            EXPECT_EQ(std::string(e.what()), path.string() + sep + c.message) << c.name;
        }
    }
    try {
        TabulatedPhaseFunction::load(k_data / "no_such_file.txt");
        ADD_FAILURE();
    } catch (const Error& e) {
        EXPECT_EQ(std::string(e.what()), "cannot read phase function file '" +
                                             (k_data / "no_such_file.txt").string() + "'");
    }
}

}  // namespace
}  // namespace dustdome::optics
