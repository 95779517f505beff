#include "dustdome/optics/extinction.h"

#include "dustdome/base/error.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

namespace dustdome::optics {

ExtinctionLaw parseExtinctionLaw(std::string_view name) {
    if (name == "ccm89") return ExtinctionLaw::Ccm89;
    if (name == "od94") return ExtinctionLaw::Od94;
    throw Error("unknown extinction law '" + std::string(name) + "' (expected ccm89 or od94)");
}

std::string_view extinctionLawName(ExtinctionLaw law) {
    return law == ExtinctionLaw::Ccm89 ? "ccm89" : "od94";
}

void validateRv(double rv) {
    if (!std::isfinite(rv) || rv < k_minRv || rv > k_maxRv) {
        char buf[160];
        std::snprintf(buf, sizeof buf,
                      "R_V %g is outside [%g, %g], the range of the extinction laws", rv, k_minRv,
                      k_maxRv);
        throw Error(buf);
    }
}

namespace {

// Horner evaluation of c[0] + c[1] y + ... .
template <std::size_t N>
double poly(const double (&c)[N], double y) {
    double v = 0.0;
    for (std::size_t i = N; i-- > 0;) v = v * y + c[i];
    return v;
}

struct Ab {
    double a, b;
};

Ab coefficients(double x, ExtinctionLaw law) {
    x = std::clamp(x, 0.3, 10.0);
    if (x < 1.1) {
        // Infrared, CCM89 eq. 2.
        const double p = std::pow(x, 1.61);
        return {0.574 * p, -0.527 * p};
    }
    if (x < 3.3) {
        // Optical/near-IR, y = x − 1.82.
        const double y = x - 1.82;
        if (law == ExtinctionLaw::Od94) {
            // O'Donnell 1994, eq. 2.
            static constexpr double a[] = {1.0,    0.104,  -0.609, 0.701, 1.137,
                                           -1.718, -0.827, 1.647,  -0.505};
            static constexpr double b[] = {0.0,    1.952, 2.908,   -3.989, -7.985,
                                           11.102, 5.491, -10.805, 3.347};
            return {poly(a, y), poly(b, y)};
        }
        // CCM89 eq. 3.
        static constexpr double a[] = {1.0,     0.17699, -0.50447, -0.02427,
                                       0.72085, 0.01979, -0.77530, 0.32999};
        static constexpr double b[] = {0.0,      1.41338,  2.28305, 1.07233,
                                       -5.38434, -0.62251, 5.30260, -2.09002};
        return {poly(a, y), poly(b, y)};
    }
    if (x < 8.0) {
        // Ultraviolet, CCM89 eq. 4.
        double fa = 0.0, fb = 0.0;
        if (x >= 5.9) {
            const double d = x - 5.9;
            fa = -0.04473 * d * d - 0.009779 * d * d * d;
            fb = 0.2130 * d * d + 0.1207 * d * d * d;
        }
        return {1.752 - 0.316 * x - 0.104 / ((x - 4.67) * (x - 4.67) + 0.341) + fa,
                -3.090 + 1.825 * x + 1.206 / ((x - 4.62) * (x - 4.62) + 0.263) + fb};
    }
    // Far ultraviolet, CCM89 eq. 5.
    const double d = x - 8.0;
    return {-1.073 - 0.628 * d + 0.137 * d * d - 0.070 * d * d * d,
            13.670 + 4.257 * d - 0.420 * d * d + 0.374 * d * d * d};
}

}  // namespace

double extinctionRatio(double wavelengthUm, double rv, ExtinctionLaw law) {
    validateRv(rv);
    if (!(wavelengthUm > 0.0) || !std::isfinite(wavelengthUm)) {
        char buf[96];
        std::snprintf(buf, sizeof buf, "wavelength %g um must be positive", wavelengthUm);
        throw Error(buf);
    }
    // A_λ/A_V = a(x) + b(x)/R_V (CCM89 eq. 1).
    const Ab c = coefficients(1.0 / wavelengthUm, law);
    return c.a + c.b / rv;
}

Rgb channelExtinctionRatios(double rv, ExtinctionLaw law) {
    Rgb k;
    k.r = extinctionRatio(johnsonBand(Band::R).effectiveWavelengthUm, rv, law);
    k.g = 1.0;  // the reference band; see the header
    k.b = extinctionRatio(johnsonBand(Band::B).effectiveWavelengthUm, rv, law);
    return k;
}

}  // namespace dustdome::optics
