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

// The sky's own exposure (docs/sky.md "Exposure"): the factor on a distant star's flux that shows
// the sky at 2^skyExposureStops times its reference brightness whatever the camera's exposure, as
// RenderScene::backgroundGain does for the background: the frame's radiance is multiplied by
// 2^cameraExposureStops before the display's view, so the factor is 2^(sky − camera) · k. The
// reference k: a star of flux zeroPointFlux (the catalog's V = 0, sky::fluxFromMagnitude(0)) has
// its core's peak radiance, (1 − h) F k / (2π σ²) (star_psf.glsl's Gaussian core), at 1, the
// display's white, on a 4K 180° domemaster's zenith pixel (σ = starCoreSigma(π / 4096)). A star
// at the embedded catalog's limit, V = 6.5, then peaks at 10^(−2.6) = 2.5e-3 of white, about 8
// sRGB codes above black: just visible in a dark dome.
double skyFluxGain(double zeroPointFlux, double skyExposureStops, double cameraExposureStops);

// The stars as points (star_image.h), in star order, each dimmed by distantStarTransmittance,
// with PointFootprint{minRadiance}; stars of no flux are kept (they draw nothing). What
// distantStarImages draws, for a drawing of its own (GpuPointImages, gpu_point_images.h).
std::vector<PointSource> distantStarPoints(const RenderScene& scene,
                                           std::span<const DistantStar> stars, const View& view,
                                           const MarchSettings& settings, double minRadiance);

// The images of the stars in the view, dimmed by distantStarTransmittance, handed to `add` a chunk
// at a time (a bounded number of images in memory), in star order, those that land nowhere left
// out: addStarImages(chunk, img) or forEachStarRow add them deterministically. Each star's image
// is pointImage's (star_image.h) with PointFootprint{minRadiance}: its glare drawn only as far as
// it stays above minRadiance (0: the whole 4° disc), the rest of its flux in the core, so its
// pixels' radiance times solid angle sums to its flux where the whole footprint is shown.
void distantStarImages(const RenderScene& scene, std::span<const DistantStar> stars,
                       const View& view, const MarchSettings& settings, double minRadiance,
                       const std::function<void(std::span<const StarImage>)>& add);

// The same images added together into one image over the pixels they touch (an empty rect when
// none lands), in star order: for a few stars (the tests); a sky's are added where they go.
StarImage distantStarImage(const RenderScene& scene, std::span<const DistantStar> stars,
                           const View& view, const MarchSettings& settings, double minRadiance);

}  // namespace dustdome::render
