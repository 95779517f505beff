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

namespace {

// Pixel coordinates (x right, y down) of a world direction, or false where the view does not
// show it.
bool pixelPoint(const View& view, const glm::dvec3& dir, double& px, double& py) {
    double u, v;
    if (!view.project(dir, u, v)) return false;
    px = (u + 1.0) * 0.5 * view.width;
    py = (v + 1.0) * 0.5 * view.height;
    return std::isfinite(px) && std::isfinite(py);
}

// What one star needs for its pass over the rows: its footprint and the weights that make its
// pixels sum to its flux.
struct Footprint {
    image::PixelRect box;  // pixels the function can reach (may extend past the image)
    glm::dvec3 dir{0.0};
    double sigma = 0.0;
    double coreWeight = 0.0, haloWeight = 0.0;  // (1 − h)/ΣGΩ and h/ΣHΩ
    optics::Rgb flux{0.0, 0.0, 0.0};
    bool drawn = false;
};

// The pixel box that directions within θ_max of dir can fall on: the rim of the cone as the view
// projects it (32 points), and where part of the rim is not shown, the box the local scale gives.
image::PixelRect coneBox(const View& view, const glm::dvec3& dir, double px, double py,
                         double radius) {
    const glm::dvec3 helper = std::abs(dir.x) < 0.9 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0);
    const glm::dvec3 e1 = glm::normalize(glm::cross(dir, helper)), e2 = glm::cross(dir, e1);
    double x0 = px, x1 = px, y0 = py, y1 = py;
    bool partial = false;
    for (int k = 0; k < 32; ++k) {
        const double phi = 2.0 * std::numbers::pi * k / 32.0;
        const glm::dvec3 q =
            std::cos(radius) * dir + std::sin(radius) * (std::cos(phi) * e1 + std::sin(phi) * e2);
        double qx, qy;
        if (!pixelPoint(view, q, qx, qy)) {
            partial = true;
            continue;
        }
        x0 = std::min(x0, qx), x1 = std::max(x1, qx), y0 = std::min(y0, qy), y1 = std::max(y1, qy);
    }
    if (partial) {
        double scale = 0.0;
        constexpr double step = 1e-5;
        for (const glm::dvec3& e : {e1, e2}) {
            double qx, qy;
            if (pixelPoint(view, std::cos(step) * dir + std::sin(step) * e, qx, qy))
                scale = std::max(scale, std::hypot(qx - px, qy - py) / step);
        }
        x0 = std::min(x0, px - radius * scale), x1 = std::max(x1, px + radius * scale);
        y0 = std::min(y0, py - radius * scale), y1 = std::max(y1, py + radius * scale);
    }
    const int w = view.width, h = view.height;
    auto clampTo = [](double v, int lo, int hi) {
        return int(std::clamp(v, double(lo), double(hi)));
    };
    return {clampTo(std::floor(x0) - 1, -w, 2 * w), clampTo(std::floor(y0) - 1, -h, 2 * h),
            clampTo(std::ceil(x1) + 2, -w, 2 * w), clampTo(std::ceil(y1) + 2, -h, 2 * h)};
}

// The function's two unnormalized parts at a pixel, or false where the pixel has no direction
// or lies beyond θ_max.
bool psfAt(const View& view, const StarPsfConstants& k, const Footprint& f, int x, int y,
           double cosMax, double& g, double& hh) {
    const double u = 2.0 * (x + 0.5) / view.width - 1.0, v = 2.0 * (y + 0.5) / view.height - 1.0;
    glm::dvec3 d;
    if (!view.directionPastEdge(u, v, d)) return false;
    if (glm::dot(d, f.dir) <= cosMax) return false;  // cheap rejection before the angle
    const double theta = std::atan2(glm::length(glm::cross(d, f.dir)), glm::dot(d, f.dir));
    if (theta >= k.haloRadius) return false;
    // Beyond 9σ the core is below 3e-18 of its peak (as star_image.cpp).
    g = theta < 9.0 * f.sigma ? starPsfCore(theta, f.sigma) : 0.0;
    hh = starPsfHalo(theta);
    return true;
}

}  // namespace

StarImage distantStarImage(const RenderScene& scene, std::span<const DistantStar> stars,
                           const View& view, const MarchSettings& settings) {
    const StarPsfConstants k = starPsfConstants();
    const double cosMax = std::cos(k.haloRadius);
    const image::PixelRect writable{std::max(0, view.region.x0), std::max(0, view.region.y0),
                                    std::min(view.width, view.region.x1),
                                    std::min(view.height, view.region.y1)};
    const std::vector<optics::Rgb> trans =
        distantStarTransmittance(scene, view.camera.position, stars, settings);

    // Pass 1, per star: the footprint and the sums that normalize each part (star_image.h).
    std::vector<Footprint> fp(stars.size());
    tbb::parallel_for(std::size_t(0), stars.size(), [&](std::size_t i) {
        Footprint& f = fp[i];
        f.dir = glm::normalize(stars[i].direction);
        double px, py;
        if (!pixelPoint(view, f.dir, px, py)) return;
        f.box = coneBox(view, f.dir, px, py, k.haloRadius);
        const image::PixelRect out{std::max(f.box.x0, writable.x0), std::max(f.box.y0, writable.y0),
                                   std::min(f.box.x1, writable.x1),
                                   std::min(f.box.y1, writable.y1)};
        if (out.empty()) return;
        f.sigma = starPsfCoreSigma(
            std::sqrt(view.pixelSolidAngle(int(std::floor(px)), int(std::floor(py)))));
        double cs = 0.0, hs = 0.0;
        for (int y = f.box.y0; y < f.box.y1; ++y)
            for (int x = f.box.x0; x < f.box.x1; ++x) {
                double g, hh;
                if (!psfAt(view, k, f, x, y, cosMax, g, hh)) continue;
                const double omega = view.pixelSolidAngle(x, y);
                cs += g * omega;
                hs += hh * omega;
            }
        if (!(cs > 0.0) || !(hs > 0.0)) return;
        f.coreWeight = (1.0 - k.haloFraction) / cs;
        f.haloWeight = k.haloFraction / hs;
        f.flux = {stars[i].flux.r * trans[i].r, stars[i].flux.g * trans[i].g,
                  stars[i].flux.b * trans[i].b};
        f.box = out;  // from here on, the pixels written
        f.drawn = true;
    });

    StarImage img;
    image::PixelRect all{std::numeric_limits<int>::max(), std::numeric_limits<int>::max(), 0, 0};
    for (const Footprint& f : fp)
        if (f.drawn)
            all = {std::min(all.x0, f.box.x0), std::min(all.y0, f.box.y0),
                   std::max(all.x1, f.box.x1), std::max(all.y1, f.box.y1)};
    if (all.x0 >= all.x1) return img;
    img.rect = all;
    img.radiance.assign(std::size_t(all.x1 - all.x0) * std::size_t(all.y1 - all.y0) * 3, 0.0f);

    // Pass 2, per band of rows: every star that reaches the band, in star order, so the sums do
    // not depend on the threads.
    constexpr int k_band = 8;
    tbb::parallel_for(all.y0, all.y1, k_band, [&](int yb) {
        const int ye = std::min(all.y1, yb + k_band);
        for (const Footprint& f : fp) {
            if (!f.drawn || f.box.y1 <= yb || f.box.y0 >= ye) continue;
            for (int y = std::max(yb, f.box.y0); y < std::min(ye, f.box.y1); ++y)
                for (int x = f.box.x0; x < f.box.x1; ++x) {
                    const double u = 2.0 * (x + 0.5) / view.width - 1.0,
                                 v = 2.0 * (y + 0.5) / view.height - 1.0;
                    if (!view.hasRay(u, v)) continue;
                    double g, hh;
                    if (!psfAt(view, k, f, x, y, cosMax, g, hh)) continue;
                    // L = F · ((1 − h) G / ΣGΩ + h H / ΣHΩ) (star_psf.glsl).
                    const double p = f.coreWeight * g + f.haloWeight * hh;
                    img.at(x, y, 0) += float(f.flux.r * p);
                    img.at(x, y, 1) += float(f.flux.g * p);
                    img.at(x, y, 2) += float(f.flux.b * p);
                }
        }
    });
    return img;
}

}  // namespace dustdome::render
