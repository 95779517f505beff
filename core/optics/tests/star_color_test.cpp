// Star colors from the Planck spectrum over the Johnson passbands.
#include "dustdome/optics/star_color.h"
#include "dustdome/base/error.h"
#include "dustdome/optics/spectral_types.h"

#include <gtest/gtest.h>

#include <cmath>

namespace dustdome::optics {
namespace {

TEST(StarColor, TheSunIsWhite) {
    const Rgb sun = starColor(5772.0);
    EXPECT_NEAR(sun.r, 1.0, 1e-12);
    EXPECT_EQ(sun.g, 1.0);
    EXPECT_NEAR(sun.b, 1.0, 1e-12);
    // The G2V preset (5770 K, Pecaut & Mamajek) is white to 0.1%.
    const Rgb g2v = starColor(*spectralTypeTemperature("G2V"));
    EXPECT_NEAR(g2v.r, 1.0, 1e-3);
    EXPECT_NEAR(g2v.b, 1.0, 1e-3);
}

TEST(StarColor, HotterIsBluer) {
    double previousBr = 0.0;
    for (double t = 2000.0; t <= 60000.0; t *= 1.2) {
        const Rgb c = starColor(t);
        const double br = c.b / c.r;
        EXPECT_GT(br, previousBr) << t;
        previousBr = br;
    }
    const Rgb o5 = starColor(*spectralTypeTemperature("O5V"));
    const Rgb m0 = starColor(*spectralTypeTemperature("M0V"));
    EXPECT_GT(o5.b, 1.0);
    EXPECT_LT(o5.r, 1.0);
    EXPECT_LT(m0.b, 1.0);
    EXPECT_GT(m0.r, 1.0);
}

// ∫ λ^-n dλ over a band, analytic.
double powerIntegral(Band b, int n) {
    const JohnsonBand& j = johnsonBand(b);
    const double lo = (j.centreNm - j.halfWidthNm) * 1e-9, hi = (j.centreNm + j.halfWidthNm) * 1e-9;
    return (std::pow(lo, 1 - n) - std::pow(hi, 1 - n)) / (n - 1);
}

TEST(StarColor, PlanckIntegralMatchesItsLimits) {
    // Rayleigh-Jeans, hc/λkT ≪ 1: B_λ → 2ckT/λ⁴, so the band radiance → 2ckT ∫λ⁻⁴ dλ. At 1e6 K
    // hc/λkT ≈ 0.03 over the bands; the first correction is −x/2, i.e. ≤ 1.6%.
    const double c = 299792458.0, k = 1.380649e-23, h = 6.62607015e-34;
    for (Band b : {Band::B, Band::V, Band::R}) {
        const double rj = 2.0 * c * k * 1e6 * powerIntegral(b, 4);
        EXPECT_NEAR(planckBandRadiance(1e6, b) / rj, 1.0, 0.02);
        EXPECT_LT(planckBandRadiance(1e6, b), rj);
        // Wien, hc/λkT ≫ 1: at 1000 K, x ≈ 20-33, B_λ = 2hc²/λ⁵ e^{−x} to 1e-9. Compare against
        // an independent midpoint sum of Wien's law with 20 000 intervals (error ~1e-8).
        const JohnsonBand& j = johnsonBand(b);
        const double lo = (j.centreNm - j.halfWidthNm) * 1e-9,
                     hi = (j.centreNm + j.halfWidthNm) * 1e-9;
        double wien = 0.0;
        const int n = 20000;
        for (int i = 0; i < n; ++i) {
            const double l = lo + (i + 0.5) * (hi - lo) / n;
            wien += 2 * h * c * c / std::pow(l, 5) * std::exp(-h * c / (l * k * 1000.0));
        }
        wien *= (hi - lo) / n;
        EXPECT_NEAR(planckBandRadiance(1000.0, b) / wien, 1.0, 1e-6);
    }
    // The asymptotic colour of a very hot star follows from those ratios.
    const Rgb hot = starColor(1e6);
    auto rjRatio = [&](Band b) { return powerIntegral(b, 4) / planckBandRadiance(5772.0, b); };
    EXPECT_NEAR(hot.b / (rjRatio(Band::B) / rjRatio(Band::V)), 1.0, 0.02);
}

TEST(StarColor, SpecOverridesAndScales) {
    StarColorSpec s;
    s.spectralType = "B5V";
    s.luminosity = 3.0;
    const Rgb b5 = starColor(15700.0);
    const Rgb l = starChannelLuminosity(s);
    EXPECT_DOUBLE_EQ(l.r, 3.0 * b5.r);
    EXPECT_DOUBLE_EQ(l.g, 3.0);
    EXPECT_DOUBLE_EQ(l.b, 3.0 * b5.b);
    s.temperatureK = 5772.0;  // an explicit temperature wins over the type
    EXPECT_NEAR(starChannelLuminosity(s).b, 3.0, 1e-12);
    s.color = Rgb{0.1, 0.2, 0.3};  // an explicit color wins over both
    const Rgb c = starChannelLuminosity(s);
    EXPECT_DOUBLE_EQ(c.r, 0.3);
    EXPECT_DOUBLE_EQ(c.g, 0.6);
    EXPECT_DOUBLE_EQ(c.b, 0.9);
}

TEST(StarColor, BadSpecsAreNamed) {
    auto message = [](StarColorSpec s) {
        try {
            s.validate();
        } catch (const Error& e) {
            return std::string(e.what());
        }
        return std::string("(no error)");
    };
    StarColorSpec s;
    s.spectralType = "B6X";
    EXPECT_EQ(message(s),
              "unknown spectral type 'B6X' (did you mean 'B6V'?) (known: O3-M9 V, O3-M5 IV, III, "
              "II, Ib, Iab, Ia, I; e.g. B1V, K3III, M2Iab)");
    s = {};
    EXPECT_EQ(message(s), "a star needs a temperature, a spectral type or a color");
    s.temperatureK = 500.0;
    EXPECT_EQ(message(s), "star temperature 500 K is outside [1000, 1e+06] K");
    s.temperatureK = 6000.0;
    s.luminosity = -1.0;
    EXPECT_EQ(message(s), "star luminosity -1 must be finite and non-negative");
    s.luminosity = 1.0;
    s.color = Rgb{1.0, NAN, 0.0};
    EXPECT_EQ(message(s), "star color (1, nan, 0) must be finite and non-negative");
}

}  // namespace
}  // namespace dustdome::optics
