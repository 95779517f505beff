#pragma once
// The CPU reference renderer: the model of paper 000 sections 4-5 (DESIGN.md), in double
// precision, with fine steps and its own code. The tests trust it as the truth for the GPU path,
// and it is the fallback when no GL context can be made.
#include "dustdome/image/exr.h"
#include "dustdome/render/render_scene.h"
#include "dustdome/render/view.h"

namespace dustdome::render {

// Renders an RGB image of view.width x view.height (channels R, G, B: the Johnson R, V, B bands),
// scene-linear radiance. Multithreaded over rows; deterministic.
image::Image renderCpu(const RenderScene& scene, const View& view, const MarchSettings& settings);

// The radiance along one ray through pyramid level `level` (no stars' point images), and the
// per-channel transmittance along the whole ray. Exposed for tests.
struct RaySample {
    optics::Rgb radiance;
    optics::Rgb transmittance{1.0, 1.0, 1.0};
};
RaySample marchRayCpu(const RenderScene& scene, int level, const glm::dvec3& origin,
                      const glm::dvec3& direction, double maxDistance,
                      const MarchSettings& settings);

// Adds the stars' point images to an image of the view: each star's flux, dimmed by the dust
// between the camera and the star, spread by the point-spread function of the angle to the star
// (render/star_image.h, which has the pieces: starImages and addStarImages).
void drawStarsCpu(const RenderScene& scene, const View& view, const MarchSettings& settings,
                  image::Image& img);

// The background's radiance in a world direction (bilinear, wrapping around in longitude).
optics::Rgb sampleBackground(const image::Image& equirect, const glm::dvec3& direction);

// Adds the background seen through the dust: transmittance (channels R, G, B, the level-0
// transmittance of each pixel's ray) times the background in the pixel's direction. Both
// renderers composite it after the multires combination, which it must not enter: it is not
// scattered light.
void compositeBackground(const RenderScene& scene, const View& view,
                         const image::Image& transmittance, image::Image& img);

// Paper 000 section 4.2, Fig. 6: from images I_0 ... I_n (I_i at level i, each half the size of
// the previous), D = 0; for j = n..1: D ← up(D + max(0, I_j − down(I_{j−1}))) at level j−1;
// result I_0 + D. Sizes: ceil(W_{j−1} / 2).
image::Image combineMultires(const std::vector<image::Image>& levels);

}  // namespace dustdome::render
