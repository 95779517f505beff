#include "dustdome/render/sky_image.h"

#include "dustdome/render/cpu_renderer.h"

#include <tbb/parallel_for.h>

#include <glm/geometric.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace dustdome::render {

std::vector<optics::Rgb> distantStarTransmittance(const RenderScene& scene,
                                                  const glm::dvec3& origin,
                                                  std::span<const DistantStar> stars,
                                                  const MarchSettings& settings) {
    // The dust alone: the march's radiance (scattered light of the show's stars) is not wanted
    // here, only its transmittance, which does not depend on the stars.
    RenderScene dust = scene;
    dust.stars.clear();
    dust.emission = nullptr;
    std::vector<optics::Rgb> t(stars.size());
    tbb::parallel_for(std::size_t(0), stars.size(), [&](std::size_t i) {
        t[i] = marchRayCpu(dust, 0, origin, stars[i].direction,
                           std::numeric_limits<double>::infinity(), settings)
                   .transmittance;
    });
    return t;
}

double skyMinRadiance(double exposure) {
    // A quarter of the 8-bit display's first step, as linear light: sRGB's encoding is linear
    // below 0.0031308, V = 12.92 L (IEC 61966-2-1), so a code value of 1/4 is L = 0.25 / 255
    // / 12.92 of display white; the frame's radiance is multiplied by `exposure` before the view.
    return 0.25 / 255.0 / 12.92 / exposure;
}

double skyFluxGain(double zeroPointFlux, double skyExposureStops, double cameraExposureStops) {
    // sky_image.h: k (1 − h) F₀ / (2π σ²) = 1 for σ at a 4K 180° domemaster's zenith, where a
    // pixel subtends π / 4096 rad (DESIGN.md "Conventions": N/π pixels per radian).
    const double sigma = starPsfCoreSigma(std::numbers::pi / 4096.0);
    const double k = 2.0 * std::numbers::pi * sigma * sigma /
                     ((1.0 - starPsfConstants().haloFraction) * zeroPointFlux);
    return k * std::exp2(skyExposureStops - cameraExposureStops);
}

std::vector<PointSource> distantStarPoints(const RenderScene& scene,
                                           std::span<const DistantStar> stars, const View& view,
                                           const MarchSettings& settings, double minRadiance) {
    const std::vector<optics::Rgb> trans =
        distantStarTransmittance(scene, view.camera.position, stars, settings);
    std::vector<PointSource> points(stars.size());
    tbb::parallel_for(std::size_t(0), stars.size(), [&](std::size_t i) {
        const DistantStar& s = stars[i];
        const optics::Rgb& t = trans[i];
        points[i] = {glm::normalize(s.direction),
                     {s.flux.r * t.r, s.flux.g * t.g, s.flux.b * t.b},
                     PointFootprint{minRadiance}};
    });
    return points;
}

void distantStarImages(const RenderScene& scene, std::span<const DistantStar> stars,
                       const View& view, const MarchSettings& settings, double minRadiance,
                       const std::function<void(std::span<const StarImage>)>& add) {
    const std::vector<PointSource> points = distantStarPoints(scene, stars, view, settings, minRadiance);
    // Each star's image by the one function that draws a point (star_image.h), a chunk of stars
    // at a time. The chunk's images are kept from one chunk to the next, so that their buffers
    // are reused rather than allocated again.
    constexpr std::size_t k_chunk = 4096;
    std::vector<StarImage> images;
    std::vector<char> drawn;
    for (std::size_t first = 0; first < points.size(); first += k_chunk) {
        const std::size_t n = std::min(k_chunk, points.size() - first);
        images.resize(n);
        drawn.assign(n, 0);
        tbb::parallel_for(std::size_t(0), n, [&](std::size_t j) {
            const PointSource& p = points[first + j];
            drawn[j] = pointImage(view, p.direction, p.flux, p.footprint, images[j]);
            if (!drawn[j]) images[j].rect = {};
        });
        add(std::span<const StarImage>(images.data(), n));
    }
}

StarImage distantStarImage(const RenderScene& scene, std::span<const DistantStar> stars,
                           const View& view, const MarchSettings& settings, double minRadiance) {
    StarImage sum;
    distantStarImages(scene, stars, view, settings, minRadiance, [&](std::span<const StarImage> chunk) {
        // The sum grown to the union of its rect and the chunk's.
        image::PixelRect all = sum.rect;
        for (const StarImage& s : chunk) {
            if (s.rect.empty()) continue;
            all = all.empty() ? s.rect
                              : image::PixelRect{std::min(all.x0, s.rect.x0), std::min(all.y0, s.rect.y0),
                                                 std::max(all.x1, s.rect.x1), std::max(all.y1, s.rect.y1)};
        }
        if (all.empty()) return;
        if (all.x0 != sum.rect.x0 || all.y0 != sum.rect.y0 || all.x1 != sum.rect.x1 ||
            all.y1 != sum.rect.y1) {
            StarImage grown;
            grown.rect = all;
            grown.radiance.assign(std::size_t(all.pixels()) * 3, 0.0f);
            for (int y = sum.rect.y0; y < sum.rect.y1; ++y)
                for (int x = sum.rect.x0; x < sum.rect.x1; ++x)
                    for (int c = 0; c < 3; ++c) grown.at(x, y, c) = sum.at(x, y, c);
            sum = std::move(grown);
        }
        forEachStarRow(chunk, [&](const StarImage& s, int y) {
            for (int x = s.rect.x0; x < s.rect.x1; ++x)
                for (int c = 0; c < 3; ++c) sum.at(x, y, c) += s.at(x, y, c);
        });
    });
    return sum;
}

}  // namespace dustdome::render
