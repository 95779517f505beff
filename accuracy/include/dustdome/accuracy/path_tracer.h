#pragma once
// The exact reference (issue 10 item 1): a Monte-Carlo volumetric path tracer that solves the full
// radiative transfer equation with multiple scattering in the scenes the fast renderer takes
// (render::RenderScene), the transport that paper 000 says its method approximates.
//
// Scheme (docs/accuracy.md "The reference"): backward paths from the camera, one channel at a
// time, with the direct light of the point stars gathered along every path segment.
//  - Point stars cannot be hit by a path, so light from them can only be gathered by connecting
//    to them; a forward photon scheme would need a density estimate at the camera instead
//    (biased). Each segment of a path gathers each star's singly scattered light along its whole
//    line through the medium by multiple importance sampling of uniform and equiangular
//    positions (Kulla & Fajardo 2012), the latter with a density that cancels the star's 1/r²:
//    next-event estimation from points, weighted by 1/r², has a variance that diverges near a
//    point star, and views of dust around their star were the noisiest with it
//    (docs/accuracy.md "Variance near a star").
//  - Free paths through the trilinear dust grid are sampled by delta tracking against a global
//    majorant, and the transmittance of each connection by ratio tracking: both unbiased for any
//    density field, with no step size (the fast renderer's step is one of the things measured).
//  - Channels are traced separately (σ_ext differs per channel by k_c), so each is a plain
//    monochromatic estimator; albedo, phase function and the extinction ratios are the scene's.
// Unbiased except for a cap on scatterings per path (ReferenceSettings::maxScatterings; the
// number of capped paths is reported). Deterministic for a seed whatever the thread count: each
// pixel has its own random stream and sums its samples in order.
//
// What it renders: the radiance of render::renderCpu with drawStars = false (stars' point images
// are a separate, exact term both renderers would share), at each pixel's centre like renderCpu
// (or averaged over the pixel, ReferenceSettings::pixelArea):
// scattered starlight (any number of scatterings), emission (which is scattered too: the fast
// renderer does not scatter emission, a model difference that is measured), the background seen
// through and scattered by the dust, and the interstellar extinction exp(−k_c τ_ISM).
#include "dustdome/image/exr.h"
#include "dustdome/optics/phase_function.h"
#include "dustdome/render/render_scene.h"
#include "dustdome/render/view.h"

#include <cstdint>
#include <functional>

namespace dustdome::accuracy {

struct ReferenceSettings {
    int samplesPerPixel = 64;  // paths per pixel and channel
    std::uint64_t seed = 1;
    // A path that has scattered this often ends (the only bias; counted in ReferenceStats).
    int maxScatterings = 100000;
    // Each path through a uniform random position in its pixel: the pixel's mean radiance,
    // whose sum times the pixels' solid angles is the image's flux without the pixel-centre
    // quadrature's error (docs/accuracy.md "The spheres"). Off: the pixel's centre, as renderCpu
    // samples it.
    bool pixelArea = false;
    void validate() const;  // throws dustdome::Error naming the field
};

struct ReferenceStats {
    std::uint64_t paths = 0;
    std::uint64_t realCollisions = 0;
    std::uint64_t cappedPaths = 0;  // paths ended by maxScatterings
    double seconds = 0.0;
};

struct ReferenceImage {
    image::Image radiance;       // channels R, G, B, scene-linear (as renderCpu)
    image::Image standardError;  // the Monte-Carlo standard error of each value
    ReferenceStats stats;
};

// scene: as for renderCpu (dust level 0 is used; stars need positions and luminosities only, their
// illumination grids are not read); phase: the phase function the scene's table was made with.
// Throws dustdome::Error for an invalid scene or settings.
ReferenceImage renderReference(const render::RenderScene& scene, const optics::PhaseFunction& phase,
                               const render::View& view, const ReferenceSettings& settings);

// The Monte-Carlo noise of a reference image over a region: among its lit pixels (|L| at least
// k_noiseLitFraction of the region's 99th percentile of |L|, |·| the norm of R, G, B), the 90th
// percentile of |standard error| / |L|. 0 when nothing is lit. The measure `quality: reference`
// renders down to and stamps (docs/rendering-shows.md "The reference quality").
inline constexpr double k_noiseLitFraction = 0.05;
double relativeNoise(const ReferenceImage& image, const image::PixelRect& region);

struct NoiseTarget {
    double relative = 0.02;  // the noise to reach (relativeNoise unless `measure` is set)
    int firstSamples = 16;   // paths per pixel and channel of the first pass
    int maxSamples = 4096;   // and of all passes together, at most
    // The noise of a pooled image; empty: relativeNoise over the view's region. The accuracy
    // report measures its references by the V noise of block means (docs/accuracy.md).
    std::function<double(const ReferenceImage&)> measure;
    // Stop after a pass when the 1/√n fall of the noise says that even maxSamples paths would
    // not reach the target: paths that cannot resolve it are not spent (the report's rule for
    // its heavy-tailed scenes; `quality: reference` renders on to maxSamples).
    bool stopWhenOutOfReach = false;
    // Pass p draws with the seed settings.seed + p · seedStride: a caller that gives its images
    // consecutive seeds (the report: seed + scene) keeps every pass's seed apart with a stride
    // larger than its count of images.
    std::uint64_t seedStride = 1;
};

struct ProgressiveReference {
    ReferenceImage image;     // every pass's paths, pooled
    int samplesPerPixel = 0;  // paths per pixel and channel in all
    double noise = 0;         // the target's measure of image (relativeNoise(image, view.region))
    bool met = false;         // noise <= target.relative (else maxSamples ended it)
    bool outOfReach = false;  // stopWhenOutOfReach ended it
};

// renderReference in passes until relativeNoise reaches the target: each pass adds the paths
// that the 1/√n fall of the noise says are missing (at least as many as so far, at most three
// times as many, within maxSamples), with a seed of its own (settings.seed + pass · seedStride), and is pooled
// with the ones before (sample means weighted by their paths; the standard errors combined as
// those of independent means). onPass(samplesPerPixel, noise) after each pass, for progress.
// Deterministic for settings.seed.
ProgressiveReference renderReferenceToNoise(const render::RenderScene& scene, const optics::PhaseFunction& phase,
                                            const render::View& view, const ReferenceSettings& settings,
                                            const NoiseTarget& target,
                                            const std::function<void(int, double)>& onPass = {});

// The radiance along one ray, averaged over `paths` paths (for tests and probes): mean and
// standard error per channel.
struct ReferenceRay {
    optics::Rgb mean, standardError;
};
ReferenceRay traceReferenceRay(const render::RenderScene& scene, const optics::PhaseFunction& phase,
                               const glm::dvec3& origin, const glm::dvec3& direction, int paths,
                               std::uint64_t seed, std::uint64_t stream = 0);

}  // namespace dustdome::accuracy
