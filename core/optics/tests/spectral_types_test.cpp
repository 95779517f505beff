// Spectral types and luminosity classes to effective temperatures (optics/spectral_types.h):
// the tables' own entries, log-T interpolation between them, the classes between the tabulated
// ones, and what is not a type.
#include "dustdome/optics/spectral_types.h"
#include "dustdome/optics/star_color.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

namespace dustdome::optics {
namespace {

double temperature(const std::string& type) {
    const std::optional<double> t = spectralTypeTemperature(type);
    EXPECT_TRUE(t.has_value()) << type;
    return t.value_or(0.0);
}

TEST(SpectralTypes, TheTablesEntriesAreTheirSourcesValues) {
    // shared/DESIGN.md's Pecaut & Mamajek dwarfs, and one giant and one supergiant entry of
    // Schmidt-Kaler's scale (spectral_types.h).
    EXPECT_EQ(temperature("O5V"), 41400.0);
    EXPECT_EQ(temperature("O7V"), 37900.0);
    EXPECT_EQ(temperature("O9V"), 33300.0);
    EXPECT_EQ(temperature("B0V"), 31400.0);
    EXPECT_EQ(temperature("B5V"), 15700.0);
    EXPECT_EQ(temperature("B9V"), 10700.0);
    EXPECT_EQ(temperature("G2V"), 5770.0);
    EXPECT_EQ(temperature("K0III"), 4660.0);
    EXPECT_EQ(temperature("M2Iab"), 3370.0);
    EXPECT_EQ(temperature("M2Ia"), temperature("M2I"));
    EXPECT_EQ(temperature("M2Ib"), temperature("M2I"));
}

TEST(SpectralTypes, SubtypesBetweenEntriesAreInterpolatedInLogT) {
    // B1.5V halfway between B1V (26000 K) and B2V (20600 K) in ln T; K3III a third of the way
    // from K2III (4390 K) to K5III (4050 K).
    EXPECT_NEAR(temperature("B1.5V"), std::sqrt(26000.0 * 20600.0), 1e-9);
    EXPECT_NEAR(temperature("K3III"), std::exp(std::log(4390.0) + (std::log(4050.0) - std::log(4390.0)) / 3.0), 1e-9);
    EXPECT_EQ(temperature("K3 III"), temperature("K3III"));
    // Subgiants halfway between dwarfs and giants, bright giants between giants and supergiants.
    EXPECT_NEAR(temperature("K0IV"), std::sqrt(5280.0 * 4660.0), 1e-9);
    EXPECT_NEAR(temperature("G5II"), std::sqrt(5050.0 * 4930.0), 1e-9);
    // Before a column's first entry, the dwarfs' (O supergiants, B giants).
    EXPECT_EQ(temperature("O9Ia"), 33300.0);
    EXPECT_EQ(temperature("B5III"), 15700.0);
}

TEST(SpectralTypes, EveryClassCoolsAlongTheSequenceAndReddens) {
    // Within each class, later types are cooler (no step back where a column meets the dwarfs'),
    // and so redder: B/R of the star colour falls.
    for (const std::string cls : {"V", "IV", "III", "II", "Iab"}) {
        double previous = 1e9, previousBr = 1e9;
        for (const char letter : std::string("OBAFGKM"))
            for (int s = 0; s < 10; ++s) {
                const std::string name = std::string(1, letter) + std::to_string(s) + cls;
                const std::optional<double> t = spectralTypeTemperature(name);
                if (!t) continue;
                EXPECT_LT(*t, previous) << name;
                const Rgb c = starColor(*t);
                EXPECT_LT(c.b / c.r, previousBr) << name;
                previous = *t;
                previousBr = c.b / c.r;
            }
    }
}

TEST(SpectralTypes, WhatIsNotATypeOfTheTablesHasNoTemperature) {
    for (const char* bad : {"", "B5", "X1V", "B1X", "B10V", "B.5V", "B1.V", "b1v", "O2V", "M7III", "M6Iab", "B1VV"})
        EXPECT_FALSE(spectralTypeTemperature(bad).has_value()) << "'" << bad << "'";
    const std::optional<SpectralType> t = parseSpectralType("B0.5Iab");
    ASSERT_TRUE(t.has_value());
    EXPECT_EQ(t->letter, 'B');
    EXPECT_EQ(t->subtype, 0.5);
    EXPECT_EQ(t->luminosityClass, LuminosityClass::Iab);
    // What to suggest: the nearest covered type of the class for a type beyond the tables, the
    // closest spelling otherwise (a missing class suggests V).
    EXPECT_EQ(spectralTypeSuggestion("M7III"), "M5III");
    EXPECT_EQ(spectralTypeSuggestion("O2V"), "O3V");
    EXPECT_EQ(spectralTypeSuggestion("M9.5V"), "M9V");
    EXPECT_EQ(spectralTypeSuggestion("B5"), "B5V");
    EXPECT_EQ(spectralTypeSuggestion("K3IIII"), "K3III");
    EXPECT_EQ(spectralTypeDidYouMean("nonsense"), "");
    // Suggestions are types of the tables, dwarfs first.
    EXPECT_EQ(spectralTypeSuggestions().front(), "O3V");
    for (const std::string& s : spectralTypeSuggestions()) EXPECT_TRUE(spectralTypeTemperature(s).has_value()) << s;
}

}  // namespace
}  // namespace dustdome::optics
