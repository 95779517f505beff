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

namespace {

// Adds the images of stars [first, last) (in star order, so the sums do not depend on the
// threads) to `sum`, grown first to the union of its rect and theirs.
void addInOrder(const std::vector<StarImage>& images, const std::vector<char>& drawn,
                StarImage& sum) {
    image::PixelRect all = sum.rect;
    bool any = !sum.rect.empty();
    for (std::size_t i = 0; i < images.size(); ++i) {
        if (!drawn[i]) continue;
        const image::PixelRect& r = images[i].rect;
        all = any ? image::PixelRect{std::min(all.x0, r.x0), std::min(all.y0, r.y0),
                                     std::max(all.x1, r.x1), std::max(all.y1, r.y1)}
                  : r;
        any = true;
    }
    if (!any) return;
    if (all.x0 != sum.rect.x0 || all.y0 != sum.rect.y0 || all.x1 != sum.rect.x1 ||
        all.y1 != sum.rect.y1) {
        StarImage grown;
        grown.rect = all;
        grown.radiance.assign(std::size_t(all.x1 - all.x0) * std::size_t(all.y1 - all.y0) * 3,
                              0.0f);
        for (int y = sum.rect.y0; y < sum.rect.y1; ++y)
            for (int x = sum.rect.x0; x < sum.rect.x1; ++x)
                for (int c = 0; c < 3; ++c) grown.at(x, y, c) = sum.at(x, y, c);
        sum = std::move(grown);
    }
    constexpr int k_band = 8;
    tbb::parallel_for(all.y0, all.y1, k_band, [&](int yb) {
        const int ye = std::min(all.y1, yb + k_band);
        for (std::size_t i = 0; i < images.size(); ++i) {
            if (!drawn[i]) continue;
            const StarImage& s = images[i];
            if (s.rect.y1 <= yb || s.rect.y0 >= ye) continue;
            for (int y = std::max(yb, s.rect.y0); y < std::min(ye, s.rect.y1); ++y)
                for (int x = s.rect.x0; x < s.rect.x1; ++x)
                    for (int c = 0; c < 3; ++c) sum.at(x, y, c) += s.at(x, y, c);
        }
    });
}

}  // namespace

StarImage distantStarImage(const RenderScene& scene, std::span<const DistantStar> stars,
                           const View& view, const MarchSettings& settings, double minRadiance) {
    const std::vector<optics::Rgb> trans =
        distantStarTransmittance(scene, view.camera.position, stars, settings);
    // Each star's image by the one function that draws a point (star_image.h), a chunk of stars
    // at a time (a bounded number of images in memory), added in star order.
    constexpr std::size_t k_chunk = 2048;
    StarImage sum;
    if (stars.size() > k_chunk) {
        // Several chunks: the view's writable pixels at once, rather than growing the sum.
        sum.rect = {std::max(0, view.region.x0), std::max(0, view.region.y0),
                    std::min(view.width, view.region.x1), std::min(view.height, view.region.y1)};
        if (sum.rect.empty()) return StarImage{};
        sum.radiance.assign(
            std::size_t(sum.rect.x1 - sum.rect.x0) * std::size_t(sum.rect.y1 - sum.rect.y0) * 3,
            0.0f);
    }
    std::vector<StarImage> images;
    std::vector<char> drawn;
    for (std::size_t first = 0; first < stars.size(); first += k_chunk) {
        const std::size_t n = std::min(k_chunk, stars.size() - first);
        images.assign(n, StarImage{});
        drawn.assign(n, 0);
        tbb::parallel_for(std::size_t(0), n, [&](std::size_t j) {
            const DistantStar& s = stars[first + j];
            const optics::Rgb& t = trans[first + j];
            const optics::Rgb flux{s.flux.r * t.r, s.flux.g * t.g, s.flux.b * t.b};
            drawn[j] = pointImage(view, glm::normalize(s.direction), flux,
                                  PointFootprint{minRadiance}, images[j]);
        });
        addInOrder(images, drawn, sum);
    }
    return sum;
}

}  // namespace dustdome::render
