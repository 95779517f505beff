#pragma once
// Wavelength dependence of interstellar extinction, A_λ/A_V, for a ratio of total to selective
// extinction R_V (paper 000, section 3.2). Dust depths in dustdome are V-band depths; per channel
// they scale by k_c = A_c/A_V (shared/DESIGN.md, "Channels").
#include "dustdome/optics/bands.h"

#include <string>
#include <string_view>

namespace dustdome::optics {

enum class ExtinctionLaw {
    Ccm89,  // Cardelli, Clayton & Mathis 1989, ApJ 345, 245, eqs. 2-5
    Od94,   // O'Donnell 1994, ApJ 422, 158, eq. 2 (optical); CCM89 elsewhere
};

// The range of R_V accepted: CCM89 fitted lines of sight with R_V from about 2.6 to 5.6; a little
// extrapolation either side is harmless, far beyond it a(x) + b(x)/R_V is meaningless.
inline constexpr double k_minRv = 2.0;
inline constexpr double k_maxRv = 6.0;

// Parses "ccm89" or "od94"; throws dustdome::Error naming the accepted values otherwise.
ExtinctionLaw parseExtinctionLaw(std::string_view name);
std::string_view extinctionLawName(ExtinctionLaw law);

// Throws dustdome::Error if rv is not a finite number in [k_minRv, k_maxRv].
void validateRv(double rv);

// A_λ/A_V = a(x) + b(x)/R_V at wavelength λ (µm), x = 1/λ, for 0.3 ≤ x ≤ 10 µm⁻¹ (the laws'
// range; outside it the nearest end is used). Equal to 1 at x = 1.82 µm⁻¹ (λ = 0.549 µm),
// where both laws are normalized.
double extinctionRatio(double wavelengthUm, double rv, ExtinctionLaw law = ExtinctionLaw::Ccm89);

// k_c = A_c/A_V per channel at the bands' effective wavelengths (0.70, 0.55, 0.44 µm). The V
// channel is the reference and is exactly 1: the law evaluated at 0.55 µm rather than at its
// normalization point 0.549 µm would give 0.9989 (R_V = 3.1), a difference we do not apply because
// dust depths are defined as V-band depths.
Rgb channelExtinctionRatios(double rv, ExtinctionLaw law = ExtinctionLaw::Ccm89);

}  // namespace dustdome::optics
