#pragma once
// Main-sequence effective temperatures by spectral type, from Pecaut & Mamajek (2013, ApJS 208, 9,
// Table 5, as updated online; the values quoted in shared/DESIGN.md). A star in a show may be
// given by type instead of temperature; its color then follows from the temperature
// (star_color.h).
#include <array>
#include <optional>
#include <string_view>

namespace dustdome::optics {

struct SpectralType {
    std::string_view name;
    double temperatureK;
};

inline constexpr std::array<SpectralType, 12> k_spectralTypes{{
    {"O5V", 41400.0},
    {"O7V", 37900.0},
    {"O9V", 33300.0},
    {"B0V", 31400.0},
    {"B5V", 15700.0},
    {"B9V", 10700.0},
    {"A0V", 9700.0},
    {"F0V", 7220.0},
    {"G0V", 5920.0},
    {"G2V", 5770.0},
    {"K0V", 5280.0},
    {"M0V", 3850.0},
}};

// The effective temperature of a spectral type such as "B5V", or nothing if it is not listed.
constexpr std::optional<double> spectralTypeTemperature(std::string_view name) {
    for (const SpectralType& t : k_spectralTypes)
        if (t.name == name) return t.temperatureK;
    return std::nullopt;
}

}  // namespace dustdome::optics
