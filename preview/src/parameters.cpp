#include "dustdome/preview/parameters.h"

#include "dustdome/base/error.h"

#include <algorithm>
#include <cmath>

namespace dustdome::preview {

namespace {
// Ranges: albedo above 0 (τ_opt = τ_sct / a, paper 000 sections 3.1, 4); |g| < 1 for
// Henyey-Greenstein (eq. 1); R_V of the CCM89 law's validity (2 to 6, Cardelli et al. 1989);
// temperatures of the Pecaut & Mamajek table (O5V 41400 K to M stars); multires levels below the
// pyramid's 4 levels (ScenePreparer's default).
constexpr std::array<ParameterInfo, k_parameterCount> k_info{{
    {"albedo", 0.01, 1.0, 0.05, false},
    {"g", -0.95, 0.95, 0.05, false},
    {"rv", 2.0, 6.0, 0.1, false},
    {"star_temperature", 2000.0, 50000.0, 1.1, true},
    {"star_brightness", 1e-4, 1e4, 1.4142135623730951, true},  // half a stop per press
    {"density_scale", 1e-3, 1e3, 1.25, true},
    {"exposure", -64.0, 64.0, 0.5, false},  // the show format's range (docs/show-format.md)
    {"multires", 0.0, 3.0, 1.0, false},
}};
}  // namespace

const ParameterInfo& parameterInfo(Parameter p) {
    return k_info[std::size_t(p)];
}

Parameter parameterByName(std::string_view name) {
    std::string names;
    for (int i = 0; i < k_parameterCount; ++i) {
        if (k_info[std::size_t(i)].name == name) return Parameter(i);
        names += (names.empty() ? "" : ", ") + std::string(k_info[std::size_t(i)].name);
    }
    throw Error("unknown parameter '" + std::string(name) + "' (parameters: " + names + ")");
}

void ParameterOverrides::set(Parameter p, double value) {
    const ParameterInfo& info = parameterInfo(p);
    if (!std::isfinite(value)) throw Error(std::string(info.name) + " must be finite");
    value = std::clamp(value, info.min, info.max);
    if (p == Parameter::MultiresLevels) value = std::round(value);
    m_values[std::size_t(p)] = value;
}

double ParameterOverrides::current(Parameter p, const scene::SceneState& s,
                                   const render::MarchSettings& m) const {
    if (const auto& v = get(p)) return *v;
    switch (p) {
        case Parameter::Albedo:
            return s.nebula.optics.albedo;
        case Parameter::G:
            return s.nebula.optics.g;
        case Parameter::Rv:
            return s.nebula.optics.rv;
        case Parameter::StarTemperature:
            return s.stars.empty() ? 5772.0 : s.stars.front().temperatureK;
        case Parameter::StarBrightness:
            return 1.0;
        case Parameter::DensityScale:
            return 1.0;
        case Parameter::Exposure:
            return s.camera.exposure;
        case Parameter::MultiresLevels:
            return m.multiresLevels;
    }
    return 0.0;
}

void ParameterOverrides::nudge(Parameter p, int direction, const scene::SceneState& state,
                               const render::MarchSettings& settings) {
    const ParameterInfo& info = parameterInfo(p);
    const double v = current(p, state, settings);
    set(p, info.multiplicative ? v * std::pow(info.step, direction) : v + info.step * direction);
}

void ParameterOverrides::apply(scene::SceneState& s) const {
    if (const auto& v = get(Parameter::Albedo)) s.nebula.optics.albedo = *v;
    if (const auto& v = get(Parameter::G)) s.nebula.optics.g = *v;
    if (const auto& v = get(Parameter::Rv)) s.nebula.optics.rv = *v;
    if (const auto& v = get(Parameter::StarTemperature))
        for (scene::Star& star : s.stars) {
            star.colorMode = scene::StarColorMode::Temperature;
            star.temperatureK = *v;
        }
    if (const auto& v = get(Parameter::StarBrightness))
        for (scene::Star& star : s.stars) star.luminosity *= *v;
    if (const auto& v = get(Parameter::DensityScale)) s.nebula.dust.densityScale *= *v;
    if (const auto& v = get(Parameter::Exposure)) s.camera.exposure = *v;
}

std::optional<int> ParameterOverrides::multiresLevels() const {
    if (const auto& v = get(Parameter::MultiresLevels)) return int(*v);
    return std::nullopt;
}

bool ParameterOverrides::empty() const {
    return std::none_of(m_values.begin(), m_values.end(),
                        [](const auto& v) { return v.has_value(); });
}

}  // namespace dustdome::preview
