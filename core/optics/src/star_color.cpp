#include "dustdome/optics/star_color.h"

#include "dustdome/base/format.h"
#include "dustdome/base/error.h"
#include "dustdome/base/suggest.h"
#include "dustdome/optics/spectral_types.h"

#include <cmath>
#include <cstdio>
#include <vector>

namespace dustdome::optics {

namespace {
// CODATA 2018 exact constants.
constexpr double k_h = 6.62607015e-34;  // J s
constexpr double k_c = 299792458.0;     // m/s
constexpr double k_kB = 1.380649e-23;   // J/K

// Planck's law, B_λ(T) = 2hc²/λ⁵ / (exp(hc/λkT) − 1), in W m⁻³ sr⁻¹.
double planck(double lambdaM, double t) {
    const double x = k_h * k_c / (lambdaM * k_kB * t);
    return 2.0 * k_h * k_c * k_c / std::pow(lambdaM, 5) / std::expm1(x);
}


void checkTemperature(double t) {
    if (!std::isfinite(t) || t < k_minStarTemperatureK || t > k_maxStarTemperatureK)
        throw Error("star temperature " + shortNumber(t) + " K is outside [" + shortNumber(k_minStarTemperatureK) +
                    ", " + shortNumber(k_maxStarTemperatureK) + "] K");
}
}  // namespace

double planckBandRadiance(double temperatureK, Band b) {
    checkTemperature(temperatureK);
    const JohnsonBand& band = johnsonBand(b);
    const double lo = (band.centreNm - band.halfWidthNm) * 1e-9;
    const double hi = (band.centreNm + band.halfWidthNm) * 1e-9;
    // Composite Simpson, 256 intervals: B_λ is smooth over a band, the error is ~1e-12 relative.
    constexpr int n = 256;
    const double h = (hi - lo) / n;
    double sum = planck(lo, temperatureK) + planck(hi, temperatureK);
    for (int i = 1; i < n; ++i) sum += (i % 2 ? 4.0 : 2.0) * planck(lo + i * h, temperatureK);
    return sum * h / 3.0;
}

Rgb starColor(double temperatureK) {
    checkTemperature(temperatureK);
    Rgb c;
    for (const JohnsonBand& band : k_johnsonBands)
        channel(c, band.band) = planckBandRadiance(temperatureK, band.band) /
                                planckBandRadiance(k_whiteTemperatureK, band.band);
    // Unit V channel: the hue changes with T, the visual brightness does not.
    const double v = c.g;
    return {c.r / v, 1.0, c.b / v};
}

void StarColorSpec::validate() const {
    if (!std::isfinite(luminosity) || luminosity < 0.0)
        throw Error("star luminosity " + shortNumber(luminosity) + " must be finite and non-negative");
    if (color) {
        if (!std::isfinite(color->r) || !std::isfinite(color->g) || !std::isfinite(color->b) ||
            color->r < 0.0 || color->g < 0.0 || color->b < 0.0)
            throw Error("star color (" + shortNumber(color->r) + ", " + shortNumber(color->g) + ", " +
                        shortNumber(color->b) + ") must be finite and non-negative");
        return;  // an explicit color overrides temperature and type
    }
    if (spectralType && !spectralTypeTemperature(*spectralType))
        throw Error("unknown spectral type '" + *spectralType + "'" +
                    spectralTypeDidYouMean(*spectralType) + " (known: " +
                    spectralTypeCoverage() + ")");
    if (temperatureK) checkTemperature(*temperatureK);
    if (!temperatureK && !spectralType)
        throw Error("a star needs a temperature, a spectral type or a color");
}

std::optional<double> specTemperature(const StarColorSpec& spec) {
    if (spec.temperatureK) return spec.temperatureK;
    if (spec.spectralType) return spectralTypeTemperature(*spec.spectralType);
    return std::nullopt;
}

Rgb starChannelLuminosity(const StarColorSpec& spec) {
    spec.validate();
    const Rgb c = spec.color ? *spec.color : starColor(*specTemperature(spec));
    return {c.r * spec.luminosity, c.g * spec.luminosity, c.b * spec.luminosity};
}

}  // namespace dustdome::optics
