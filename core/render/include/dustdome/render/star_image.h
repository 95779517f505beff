#pragma once
// The stars' point images: each star's flux spread over the pixels of the final image of a view
// (a domemaster, a perspective image, a cube face) by a point-spread function of the angle between
// a pixel's direction and the star's (shaders/render/star_psf.glsl; docs/rendering.md "Stars"), so
// that a star looks and weighs the same wherever it falls and whatever the image's size.
#include "dustdome/image/exr.h"
#include "dustdome/render/render_scene.h"
#include "dustdome/render/view.h"

#include <vector>

namespace dustdome::render {

// The point-spread function's constants (star_psf.glsl).
struct StarPsfConstants {
    double coreSigma;    // σ_core, rad
    double pixelFilter;  // k_pixel, in pixels
    double haloFraction; // h
    double haloAlpha;    // α, rad
    double haloBeta;     // β
    double haloRadius;   // θ_max, rad
};
StarPsfConstants starPsfConstants();

// σ of the core for a display pixel of angular size pixelAngle = √Ω (rad).
double starPsfCoreSigma(double pixelAngle);
// The unnormalized shapes G(θ; σ) and H(θ) of star_psf.glsl (1 at θ = 0).
double starPsfCore(double theta, double sigma);
double starPsfHalo(double theta);

// One star's image: radiance to add (channels R, G, B) over a rectangle of the view's pixels,
// row-major, 3 floats per pixel. Its pixels' radiance times their solid angles sums to the star's
// flux at the camera, Φ_c / (4π d²) times the dust's transmittance, for the part of the
// footprint inside the view: each part of the function is normalized by its sum over the
// footprint's pixels, weighted by each pixel's solid angle, those past the image's edge or a
// fisheye's rim included (View::directionPastEdge), so the flux is exact by construction where
// the whole footprint is shown and a star at the edge keeps the part that falls inside. Pixels
// outside view.region or without a ray are 0.
struct StarImage {
    image::PixelRect rect;
    std::vector<float> radiance;
    std::size_t index(int x, int y, int c) const {
        return (std::size_t(y - rect.y0) * std::size_t(rect.x1 - rect.x0) + std::size_t(x - rect.x0)) * 3 +
               std::size_t(c);
    }
    float& at(int x, int y, int c) { return radiance[index(x, y, c)]; }
    float at(int x, int y, int c) const { return radiance[index(x, y, c)]; }
};

// The images of the scene's stars that land in the view (a star behind a linear view's image
// plane, or beyond a fisheye's field of view, has none), each dimmed by the dust between the
// camera and the star (a level-0 CPU march).
std::vector<StarImage> starImages(const RenderScene& scene, const View& view, const MarchSettings& settings);

// Adds star images to an image of the view (its first three channels).
void addStarImages(const std::vector<StarImage>& stars, image::Image& img);

}  // namespace dustdome::render
