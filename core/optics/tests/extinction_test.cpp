// Extinction ratios A_λ/A_V (CCM89, O'Donnell 1994) for the renderer's channels.
#include "dustdome/optics/extinction.h"
#include "dustdome/base/error.h"

#include <gtest/gtest.h>

#include <cmath>

namespace dustdome::optics {
namespace {

TEST(Extinction, ReproducesThePapersRatios) {
    // Paper 000 section 3.2: R_V = 3.1: A_B/A_V = 1.324, A_R/A_V = 0.748; R_V = 5: 1.2 and 0.8
    // (to 1 decimal). CCM89 at the effective wavelengths 0.44/0.70 µm gives 1.3245 and 0.7502.
    // The paper's R_V = 3.1 pair is Rieke & Lebofsky's (1985) measured ratios (their table 3),
    // which CCM89's fitted law reproduces to 0.04% and 0.3%: the tolerance 0.003 (0.4%) is that
    // fit's accuracy, not Monte-Carlo noise. The band centres (445/658 nm) would miss by 1.4% and
    // 9% (below).
    const Rgb k31 = channelExtinctionRatios(3.1);
    EXPECT_NEAR(k31.b, 1.324, 0.003);
    EXPECT_NEAR(k31.r, 0.748, 0.003);
    EXPECT_EQ(k31.g, 1.0);
    // The law's own values (CCM89 eqs. 1 and 3 evaluated independently, in Python).
    EXPECT_NEAR(k31.b, 1.32452, 0.00001);
    EXPECT_NEAR(k31.r, 0.75017, 0.00001);
    const Rgb k5 = channelExtinctionRatios(5.0);
    EXPECT_NEAR(k5.b, 1.2, 0.05);
    EXPECT_NEAR(k5.r, 0.8, 0.05);
    // And to the precision the law gives (the values the docs quote).
    EXPECT_NEAR(k5.b, 1.2011, 0.0001);
    EXPECT_NEAR(k5.r, 0.7951, 0.0001);
    // At the band centres 445/658 nm the law does not give the paper's numbers (DESIGN.md).
    EXPECT_NEAR(extinctionRatio(0.445, 3.1), 1.306, 0.0005);
    EXPECT_NEAR(extinctionRatio(0.658, 3.1), 0.815, 0.0005);
}

TEST(Extinction, NormalizedAtV) {
    // a = 1, b = 0 at x = 1.82 µm⁻¹ for both laws, so A/A_V = 1 for any R_V.
    for (double rv : {2.5, 3.1, 5.0})
        for (auto law : {ExtinctionLaw::Ccm89, ExtinctionLaw::Od94})
            EXPECT_DOUBLE_EQ(extinctionRatio(1.0 / 1.82, rv, law), 1.0);
}

TEST(Extinction, O94DiffersOnlyInTheOptical) {
    // O'Donnell revised only the optical range 1.1 ≤ x < 3.3 µm⁻¹.
    for (double lambda : {0.44, 0.70})
        EXPECT_GT(std::fabs(extinctionRatio(lambda, 3.1, ExtinctionLaw::Od94) -
                            extinctionRatio(lambda, 3.1, ExtinctionLaw::Ccm89)),
                  1e-3);
    for (double lambda : {2.0, 1.0, 0.25, 0.15, 0.11})
        EXPECT_EQ(extinctionRatio(lambda, 3.1, ExtinctionLaw::Od94),
                  extinctionRatio(lambda, 3.1, ExtinctionLaw::Ccm89));
    EXPECT_NEAR(channelExtinctionRatios(3.1, ExtinctionLaw::Od94).b, 1.3222, 0.0001);
}

TEST(Extinction, PiecewiseLawIsNearlyContinuous) {
    // CCM89's ranges meet at x = 1.1 and 3.3 µm⁻¹ with small jumps (a few per cent at most).
    for (auto law : {ExtinctionLaw::Ccm89, ExtinctionLaw::Od94})
        for (double x : {1.1, 3.3}) {
            const double lo = extinctionRatio(1.0 / (x - 1e-9), 3.1, law);
            const double hi = extinctionRatio(1.0 / (x + 1e-9), 3.1, law);
            EXPECT_NEAR(lo / hi, 1.0, 0.03) << x;
        }
}

TEST(Extinction, BlueExtinguishedMoreAndLessSoForLargerRv) {
    double previous = 10.0;
    for (double rv = 2.0; rv <= 6.0; rv += 0.25) {
        const Rgb k = channelExtinctionRatios(rv);
        EXPECT_GT(k.b, 1.0);
        EXPECT_LT(k.r, 1.0);
        EXPECT_LT(k.b, previous);  // grayer dust for larger grains
        previous = k.b;
    }
}

TEST(Extinction, BadInputsAreNamed) {
    try {
        channelExtinctionRatios(1.0);
        ADD_FAILURE();
    } catch (const Error& e) {
        EXPECT_STREQ(e.what(), "R_V 1 is outside [2, 6], the range of the extinction laws");
    }
    EXPECT_THROW(extinctionRatio(0.5, NAN), Error);
    EXPECT_THROW(extinctionRatio(-0.5, 3.1), Error);
    EXPECT_EQ(parseExtinctionLaw("od94"), ExtinctionLaw::Od94);
    try {
        parseExtinctionLaw("fitzpatrick");
        ADD_FAILURE();
    } catch (const Error& e) {
        EXPECT_STREQ(e.what(), "unknown extinction law 'fitzpatrick' (expected ccm89 or od94)");
    }
}

}  // namespace
}  // namespace dustdome::optics
