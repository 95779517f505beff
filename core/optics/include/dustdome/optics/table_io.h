#pragma once
// Scattering tables as files people look at: a one-channel float EXR of S(τ, μ) and an SVG polar
// plot of the directional scattering probability in the manner of paper 000, Fig. 4.
#include "dustdome/optics/scattering_table.h"

#include <filesystem>
#include <span>
#include <string>

namespace dustdome::optics {

// The EXR's one channel.
inline constexpr const char* k_tableExrChannel = "S";

// Writes S as a one-channel ("S") 32-bit float EXR, width = μ bins from μ = −1 (left) to +1
// (right), height = τ rows from τ_min (top) to τ_max (bottom), with float attributes albedo, g
// (the phase function's mean cosine), tau_min, tau_max, photons, and string attributes phase,
// seed, normalization and cache_key. Atomic; throws dustdome::Error naming the file.
void writeScatteringTableExr(const std::filesystem::path& path, const ScatteringTable& table,
                             const ScatteringTableParams& params);

// The rows nearest to the given τ values drawn as polar curves r(θ) = B(θ)/(2πΔμ), the fraction
// of the incident light scattered per steradian, forward (θ = 0) to the right, mirrored about
// the axis (scattering is symmetric in azimuth), like paper 000 Fig. 4.
std::string scatteringPlotSvg(const ScatteringTable& table, const ScatteringTableParams& params,
                              std::span<const double> taus);
// The τ values of Fig. 4's curves (0.1 to 10), kept to those inside the table's range.
std::vector<double> defaultPlotTaus(const TableGrid& grid);

}  // namespace dustdome::optics
