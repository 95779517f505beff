#pragma once
// The paper's interactive parameters (paper 000 section 5: "albedo, g, R_V, star temperature and
// brightness, density scale" can all be changed at interactive rates, plus exposure and the
// multires levels of section 4.2), as overrides on the evaluated scene state: the show stays as
// it is, and each override can be dropped to return to the show's animated value.
#include "dustdome/render/render_scene.h"
#include "dustdome/scene/scene.h"

#include <array>
#include <optional>
#include <string>
#include <string_view>

namespace dustdome::preview {

enum class Parameter {
    Albedo = 0,
    G,
    Rv,
    StarTemperature,
    StarBrightness,  // a factor on every star's luminosity
    DensityScale,    // a factor on the dust's density_scale
    Exposure,        // stops
    MultiresLevels,
};
inline constexpr int k_parameterCount = 8;

struct ParameterInfo {
    std::string_view name;  // as the --script "set" command and the readout spell it
    double min, max;
    double step;  // one key press: added, or a factor when multiplicative
    bool multiplicative;
};
const ParameterInfo& parameterInfo(Parameter p);
// By name ("albedo", "g", "rv", "star_temperature", "star_brightness", "density_scale",
// "exposure", "multires"); throws dustdome::Error listing the names for an unknown one.
Parameter parameterByName(std::string_view name);

class ParameterOverrides {
public:
    // Sets an override, clamped to the parameter's range (multires levels rounded).
    void set(Parameter p, double value);
    void clear(Parameter p) { m_values[std::size_t(p)].reset(); }
    void clearAll() { m_values = {}; }
    const std::optional<double>& get(Parameter p) const { return m_values[std::size_t(p)]; }
    // One step up (+1) or down (-1) from the override, or from the value in `state` when there
    // is none.
    void nudge(Parameter p, int direction, const scene::SceneState& state,
               const render::MarchSettings& settings);

    // The value shown for p: the override, else the scene's (star brightness and density scale
    // show the factor, 1 without an override).
    double current(Parameter p, const scene::SceneState& state,
                   const render::MarchSettings& settings) const;

    void apply(scene::SceneState& state) const;
    // The multires levels asked for (the frame pipeline's FrameRequest::multiresLevels), or
    // nothing: the automatic rule's.
    std::optional<int> multiresLevels() const;

    bool empty() const;

private:
    std::array<std::optional<double>, k_parameterCount> m_values{};
};

}  // namespace dustdome::preview
