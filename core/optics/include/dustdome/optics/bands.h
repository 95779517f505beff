#pragma once
// The renderer's three channels are the Johnson B, V and R bands, treated as the blue, green and
// red channels of a scene-linear working space (shared/DESIGN.md, "Channels").
#include <array>
#include <string_view>

namespace dustdome::optics {

// One value per channel. The order follows the working space (red, green, blue), which is the
// R, V and B band in that order.
struct Rgb {
    double r = 0.0;  // Johnson R
    double g = 0.0;  // Johnson V
    double b = 0.0;  // Johnson B

    friend bool operator==(const Rgb&, const Rgb&) = default;
};

enum class Band { B = 0, V = 1, R = 2 };

struct JohnsonBand {
    Band band;
    std::string_view name;
    // Peak filter wavelength and half-width at half maximum (paper 000, section 3.2:
    // "445 ± 47 nm (B), 551 ± 44 nm (V), 658 ± 69 nm (R)"). Used for star colors (Planck
    // spectrum integrated over [centre - halfWidth, centre + halfWidth]).
    double centreNm;
    double halfWidthNm;
    // Effective wavelength for the extinction law (shared/DESIGN.md: 0.44, 0.55, 0.70 µm; these,
    // not the band centres, reproduce the paper's A_B/A_V and A_R/A_V).
    double effectiveWavelengthUm;
};

inline constexpr std::array<JohnsonBand, 3> k_johnsonBands{{
    {Band::B, "B", 445.0, 47.0, 0.44},
    {Band::V, "V", 551.0, 44.0, 0.55},
    {Band::R, "R", 658.0, 69.0, 0.70},
}};

constexpr const JohnsonBand& johnsonBand(Band b) {
    return k_johnsonBands[static_cast<int>(b)];
}

// The channel of an Rgb that holds band b.
constexpr double& channel(Rgb& c, Band b) {
    return b == Band::B ? c.b : (b == Band::V ? c.g : c.r);
}
constexpr double channel(const Rgb& c, Band b) {
    return b == Band::B ? c.b : (b == Band::V ? c.g : c.r);
}

}  // namespace dustdome::optics
