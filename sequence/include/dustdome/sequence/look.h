#pragma once
// How a delivered frame looks on a dome, measured (issue 22 item 6; docs/look.md): from the
// display-referred preview (what the projector shows), the share of the dome the nebula lights,
// what clips outside the stars' cores, and the spread of brightness inside the nebula.
#include "dustdome/fisheye/domemaster.h"
#include "dustdome/image/exr.h"
#include "dustdome/scene/scene.h"

#include <glm/vec3.hpp>

#include <vector>

namespace dustdome::sequence {

inline constexpr double k_lookBrightFraction = 0.05;  // "above 5% of display white"
inline constexpr double k_lookVisible = 1e-3;         // the visible nebula: ≥ 0.1% of white
inline constexpr double k_lookStarCoreDegrees = 0.5;  // a star's core: within 0.5° of it

struct LookMetrics {
    double domePixels = 0;      // pixels inside the circle (coverage ≥ 0.5)
    double brightFraction = 0;  // of the dome outside star cores: display luminance ≥ 5% of white
    double clippedFraction = 0;  // of the dome outside star cores: a channel at full code value
    // Of the visible nebula (display luminance ≥ k_lookVisible of white, outside star cores):
    // log10 of the 95th over the 5th percentile of display luminance; 0 when none is visible.
    double spreadDecades = 0;
    double visibleFraction = 0;  // of the dome outside star cores
};

// The stars' directions in dome space (fisheye/domemaster.h) as the state's camera sees them.
std::vector<glm::dvec3> starDomeDirections(const scene::SceneState& state, const fisheye::DomemasterSpec& spec);

// preview: a domemaster through the display transform (display-encoded R, G, B with sRGB's
// transfer function, straight alpha A = the circle's coverage), as FrameRenderer::preview gives
// it. Display luminance: the sRGB EOTF (IEC 61966-2-1) per channel, then BT.709 weights.
LookMetrics measureLook(const image::Image& preview, const fisheye::DomemasterSpec& spec,
                        const std::vector<glm::dvec3>& starDirections,
                        double starCoreDegrees = k_lookStarCoreDegrees);

}  // namespace dustdome::sequence
