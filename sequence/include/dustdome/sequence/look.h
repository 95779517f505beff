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

// How much the dust's own column reddens what the dome shows (issue 22 item 5, "reddened dense
// dust"; docs/look.md "Reddening"). The nebula's colour is compared, pixel by pixel, with the
// same frame's dust made optically thin (its density times k_lookThinDust, nothing else
// changed): thin dust scatters in proportion to k_c and shows the stars' light bluer than the
// stars (the blue veils), and the colour excess
//
//     E(B−R) = 2.5 log10[(R / B)_frame / (R / B)_thin]   (magnitudes; R, B the Johnson R and B
//                                                         channels, config.h)
//
// is how much redder the dense dust makes each pixel: the extinction exp(−k_c τ) of the light on
// its way in and out (paper 000 eq. 2), and the shadows it casts on one star's light and not
// another's. Zero where the dust is thin, whatever the stars' colours.
inline constexpr double k_lookThinDust = 1e-3;
inline constexpr double k_lookReddened = 0.1;  // magnitudes: a 10% change of R/B, visible
inline constexpr double k_lookDeeplyReddened = 0.3;

struct ReddeningMetrics {
    double measured = 0;      // pixels measured: the nebula above 5% of white, outside star cores
    double reddened = 0;      // of those, the share with E(B−R) ≥ k_lookReddened
    double deeplyReddened = 0;  // the share with E(B−R) ≥ k_lookDeeplyReddened
    double medianExcess = 0;  // E(B−R), magnitudes
    double p95Excess = 0;
};

// frame, thin: linear R, G, B (FrameRenderer::render with no stars and no background) of the
// state and of its optically thin twin; preview: the frame's display image as for measureLook,
// which picks the pixels. map, when given, receives E(B−R) per pixel as channel Y (NaN where
// nothing was measured).
ReddeningMetrics measureReddening(const image::Image& frame, const image::Image& thin, const image::Image& preview,
                                  const fisheye::DomemasterSpec& spec, const std::vector<glm::dvec3>& starDirections,
                                  double starCoreDegrees = k_lookStarCoreDegrees, image::Image* map = nullptr);

}  // namespace dustdome::sequence
