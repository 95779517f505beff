#pragma once
// The stars' point images: each star's flux spread over the pixels of the final image of a view
// (a domemaster, a perspective image, a cube face) by a point-spread function of the angle between
// a pixel's direction and the star's (shaders/render/star_psf.glsl; docs/rendering.md "Stars"), so
// that a star looks and weighs the same wherever it falls and whatever the image's size.
#include "dustdome/image/exr.h"
#include "dustdome/render/render_scene.h"
#include "dustdome/render/view.h"

#include <functional>
#include <span>
#include <vector>

namespace dustdome::render {

// The point-spread function's constants (star_psf.glsl).
struct StarPsfConstants {
    double coreSigma;     // σ_core, rad
    double pixelFilter;   // k_pixel, in pixels
    double haloFraction;  // h
    double haloAlpha;     // α, rad
    double haloBeta;      // β
    double haloRadius;    // θ_max, rad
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
        return (std::size_t(y - rect.y0) * std::size_t(rect.x1 - rect.x0) +
                std::size_t(x - rect.x0)) *
                   3 +
               std::size_t(c);
    }
    float& at(int x, int y, int c) { return radiance[index(x, y, c)]; }
    float at(int x, int y, int c) const { return radiance[index(x, y, c)]; }
};

// How much of a point image is drawn. With minRadiance 0 the whole function: the core to 9σ and
// the glare to θ_max (the show's stars). With minRadiance > 0 (radiance, the image's units) each
// part is drawn only as far as it stays above minRadiance (pointHaloRadius, pointCoreRadius), and
// the flux of the glare beyond its cut goes into the core, so the image still carries the whole
// flux: a faint star is a few pixels of core (docs/rendering.md "Stars").
//
// With glareCeiling > 0 (radiance, the image's units: the frame renderer sets it below the
// radiance the display shows as white, at the frame's exposure) the glare is a soft highlight
// rather than a linear one: where its brightest channel would exceed the ceiling M it is drawn at
// M (1 − e^(−L/M)) (an exponential shoulder, the shape of a photographic emulsion's approach to
// saturation), each channel scaled alike so that the halo keeps the star's colour, and the flux
// taken from the glare goes into the core, which may saturate. A bright star's glare then stays
// below white and grows in extent, not in level, with its brightness (issue 22 item 3).
// Before the shoulder, the glare's level is capped at k_glarePeakOverCeiling M at its centre
// (the flux taken off goes into the core): the shoulder then flattens it only within ~0.6° and
// its Moffat wing falls off smoothly beyond, instead of holding M out to θ_max and ending in a
// rim. So a star whose glare would exceed the cap is drawn with glare M (1 − e^(−30 H(θ))).
struct PointFootprint {
    double minRadiance = 0.0;
    double glareCeiling = 0.0;
};
// 30: H(θ) = 1/30 at θ ≈ 0.63° (Moffat α 10′, β 1.25).
inline constexpr double k_glarePeakOverCeiling = 30.0;

// The angle out to which the glare of a point of flux F (its brightest channel) is drawn:
// where h F H(θ) / ∫H dΩ falls to minRadiance (∫H dΩ over the whole 4° cap); 0 where even the
// glare's centre is below it, θ_max where minRadiance is 0 (or the glare reaches it).
double pointHaloRadius(double flux, double minRadiance);
// The angle out to which the core is drawn: where (1 − h) F G(θ) / (2πσ²) falls to minRadiance,
// within [3σ, 9σ] (9σ where minRadiance is 0; beyond 9σ G is below 3e-18).
double pointCoreRadius(double flux, double sigma, double minRadiance);

// A point source to draw: a world unit direction, its flux at the camera per channel (its pixels'
// radiance times solid angle sums to it, for the part of its footprint inside the view) and how
// much of its image is drawn. The show's stars (starPoints) and the sky's (sky_image.h) are these.
struct PointSource {
    glm::dvec3 direction{0.0, 0.0, -1.0};
    optics::Rgb flux{0.0, 0.0, 0.0};
    PointFootprint footprint;
};

// What drawing a point needs before its pixels, worked out once per point on the CPU for both
// executions of the drawing (pointImage here, GpuPointImages on the GPU, gpu_point_images.h):
// where it lands, its core's width, how far each part is drawn, and the pixels it touches.
struct PointSetup {
    // The point's direction where pixels are compared with it: in the basis frame of the view's
    // ray generator (View::rayBasis a rotation there, so angles are the world's), else the world.
    glm::dvec3 target{0.0};
    double px = 0.0, py = 0.0;  // the pixel point where it lands (x right, y down)
    double sigma = 0.0;         // σ of the core (starPsfCoreSigma of the pixel at the point)
    double coreRadius = 0.0;    // the core is drawn where θ < coreRadius (pointCoreRadius)
    double haloRadius = 0.0;    // the glare where θ < haloRadius (pointHaloRadius)
    double radius = 0.0;        // max of the two: the footprint's
    double tail = 0.0;          // T, the glare's integral beyond haloRadius (star_psf.glsl)
    double brightest = 0.0;     // the flux's brightest channel
    double glareCap = 0.0;      // starPartWeights' glareCap (0: no ceiling)
    double glareCeiling = 0.0;  // M (PointFootprint::glareCeiling)
    // The pixels whose shapes enter the sums (those past the image's edge or a fisheye's rim
    // included), and those written: box ∩ the view's region ∩ the image.
    image::PixelRect box, out;
};
// False where the view does not show the point or none of its footprint is written.
bool pointSetup(const View& view, const glm::dvec3& dir, const optics::Rgb& flux,
                const PointFootprint& options, PointSetup& setup);

// The image of one point source in direction dir (a world unit vector) of flux `flux` per channel
// at the camera (its pixels' radiance times solid angle sums to it, for the part of the footprint
// inside the view, as for starImages). False, and `out` untouched, where the view does not show
// it. The one function that draws a point: the show's stars (starImages) and the sky's
// (sky_image.h) both call it.
bool pointImage(const View& view, const glm::dvec3& dir, const optics::Rgb& flux,
                const PointFootprint& options, StarImage& out);

// The images of the scene's stars that land in the view (a star behind a linear view's image
// plane, or beyond a fisheye's field of view, has none), each dimmed by the dust between the
// camera and the star (a level-0 CPU march).
// Each star's whole glare (PointFootprint::minRadiance 0) under glareCeiling
// (PointFootprint::glareCeiling; the frame renderer passes the frame's, 0: linear glare).
std::vector<StarImage> starImages(const RenderScene& scene, const View& view,
                                  const MarchSettings& settings, double glareCeiling = 0.0);
// The same stars as points, in the scene's order, those the view does not show left out: what
// starImages draws (each with its dust-dimmed flux and PointFootprint{0, glareCeiling}).
std::vector<PointSource> starPoints(const RenderScene& scene, const View& view,
                                    const MarchSettings& settings, double glareCeiling = 0.0);

// Calls add(image, y) for every row y of every image, by bands of rows in parallel and, within a
// band, in the images' order: each pixel sees the images in order, whatever the threads, so sums
// made this way are deterministic. Rows of different bands may be added at the same time.
void forEachStarRow(std::span<const StarImage> stars,
                    const std::function<void(const StarImage&, int y)>& add);

// Adds star images to an image of the view (its first three channels), in order (forEachStarRow).
void addStarImages(std::span<const StarImage> stars, image::Image& img);

}  // namespace dustdome::render
