#pragma once
// Star colors: the Planck spectrum integrated over the Johnson B, V and R passbands (paper 000,
// section 3.2), relative to the Sun's so that a G2V star of 5772 K is white (1, 1, 1).
#include "dustdome/optics/bands.h"

#include <optional>
#include <string>
#include <string_view>

namespace dustdome::optics {

// The temperature that is white (IAU 2015 Resolution B3 nominal solar effective temperature).
inline constexpr double k_whiteTemperatureK = 5772.0;
// Temperatures accepted by starColor (the Planck integral is fine anywhere positive; this range
// spans every real star and keeps exp() finite).
inline constexpr double k_minStarTemperatureK = 1000.0;
inline constexpr double k_maxStarTemperatureK = 1.0e6;

// ∫ B_λ(T) dλ over band b's passband [centre − halfWidth, centre + halfWidth] (W m⁻² sr⁻¹),
// with Planck's law B_λ = 2hc²/λ⁵ / (exp(hc/λkT) − 1), by composite Simpson's rule.
double planckBandRadiance(double temperatureK, Band b);

// The color of a black body of temperature T: the band radiances divided by those of the
// 5772 K white point, then scaled so that the V (green) channel is 1. The V channel carrying the
// brightness matches how astronomers quote luminosity (absolute visual magnitude), so changing a
// star's temperature changes its hue but not its visual brightness. Throws dustdome::Error for a
// temperature outside [k_minStarTemperatureK, k_maxStarTemperatureK].
Rgb starColor(double temperatureK);

// How a star's color is given in a show: by temperature, by spectral type (spectral_types.h), or
// explicitly; an explicit color overrides the other two. Luminosity scales the result.
struct StarColorSpec {
    std::optional<double> temperatureK;
    std::optional<std::string> spectralType;  // e.g. "B5V"
    std::optional<Rgb> color;                 // explicit linear color; overrides
    double luminosity = 1.0;                  // V-band luminosity, in the show's units

    // Throws dustdome::Error naming the problem (unknown type with a suggestion, temperature out
    // of range, negative or non-finite luminosity or color, nothing given).
    void validate() const;
};

// The temperature a spec stands for (explicit temperature, else its type's), if any.
std::optional<double> specTemperature(const StarColorSpec& spec);

// The per-channel luminosity Φ_c of a star: luminosity × (explicit color, or starColor(T)).
Rgb starChannelLuminosity(const StarColorSpec& spec);

}  // namespace dustdome::optics
