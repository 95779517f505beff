#pragma once
// The real sky's stars on the final image of a view (issue 23; docs/sky.md): stars at infinity,
// given by direction and flux, drawn with the stars' point-spread function of angle
// (star_image.h, shaders/render/star_psf.glsl) and dimmed per channel by the dust on each one's
// line of sight, exp(−k_c τ_V / a), from a level-0 march of the scene's own dust.
#include "dustdome/render/star_image.h"

#include <span>

namespace dustdome::render {

// A star at infinity: a world unit direction and its flux at the camera per channel before the
// dust (L_sun pc⁻²: the show's star of luminosity L at distance d has L / (4π d²)).
struct DistantStar {
    glm::dvec3 direction{0.0, 0.0, -1.0};
    optics::Rgb flux{0.0, 0.0, 0.0};
};

// The transmittance of the scene's dust from `origin` toward each star: the march of the frame's
// dust at level 0 (marchRayCpu, the same function the show's stars and the background use), the
// interstellar depth included, along rays that end past the dust box.
std::vector<optics::Rgb> distantStarTransmittance(const RenderScene& scene,
                                                  const glm::dvec3& origin,
                                                  std::span<const DistantStar> stars,
                                                  const MarchSettings& settings);

// The radiance below which a star's glare is not drawn (PointFootprint::minRadiance) for a frame
// whose radiance is multiplied by `exposure` (2^stops) before the display's view: a quarter of an
// 8-bit display step above black, linear (sRGB's linear segment; docs/sky.md "Drawing").
double skyMinRadiance(double exposure);

// The images of the stars in the view, dimmed by distantStarTransmittance, added together into
// one image over the pixels they touch (an empty rect when none lands). Each star's image is
// pointImage's (star_image.h) with PointFootprint{minRadiance}: its glare drawn only as far as it
// stays above minRadiance (0: the whole 4° disc), the rest of its flux in the core, so its
// pixels' radiance times solid angle sums to its flux where the whole footprint is shown.
// Deterministic: stars are added in star order.
StarImage distantStarImage(const RenderScene& scene, std::span<const DistantStar> stars,
                           const View& view, const MarchSettings& settings, double minRadiance);

}  // namespace dustdome::render
