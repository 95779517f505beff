#include "dustdome/render/star_image.h"

#include "dustdome/base/check.h"
#include "dustdome/render/cpu_renderer.h"

#include <tbb/parallel_for.h>

#include <glm/geometric.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace dustdome::render {

namespace star_psf {
using std::exp;
using std::pow;
using std::sqrt;
#include "render/star_psf.glsl"
}  // namespace star_psf

StarPsfConstants starPsfConstants() {
    return {star_psf::k_starCoreSigma,  star_psf::k_starPixelFilter, star_psf::k_starHaloFraction,
            star_psf::k_starHaloAlpha,  star_psf::k_starHaloBeta,    star_psf::k_starHaloRadius};
}
double starPsfCoreSigma(double pixelAngle) { return star_psf::starCoreSigma(pixelAngle); }
double starPsfCore(double theta, double sigma) { return star_psf::starCoreShape(theta, sigma); }
double starPsfHalo(double theta) { return star_psf::starHaloShape(theta); }

namespace {

// The angle between two unit vectors, accurate at small angles (where acos of the dot product
// loses half the digits).
double angleBetween(const glm::dvec3& a, const glm::dvec3& b) {
    return std::atan2(glm::length(glm::cross(a, b)), glm::dot(a, b));
}

// Two unit vectors that make an orthonormal basis with unit vector d.
void perpendiculars(const glm::dvec3& d, glm::dvec3& e1, glm::dvec3& e2) {
    const glm::dvec3 helper = std::abs(d.x) < 0.9 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0);
    e1 = glm::normalize(glm::cross(d, helper));
    e2 = glm::cross(d, e1);
}

// Pixel coordinates (x right, y down, pixel (i, j) covers [i, i+1) x [j, j+1)) of a world
// direction, or false where the view does not show it.
bool pixelPoint(const View& view, const glm::dvec3& dir, double& px, double& py) {
    double u, v;
    if (!view.project(dir, u, v)) return false;
    px = (u + 1.0) * 0.5 * view.width;
    py = (v + 1.0) * 0.5 * view.height;
    return std::isfinite(px) && std::isfinite(py);
}

// The pixels that directions within θ_max of `dir` (which lands at (px, py)) can fall on: the
// bounding box of the cone's rim as the view projects it, widened by a pixel. Where part of the
// rim is not shown (beyond a fisheye's field of view, behind a linear view's plane), the box the
// local scale at the star gives is added. The box may reach beyond the image: the normalization
// counts those pixels where the view's projection extends there.
image::PixelRect footprint(const View& view, const glm::dvec3& dir, double px, double py) {
    const double R = star_psf::k_starHaloRadius;
    glm::dvec3 e1, e2;
    perpendiculars(dir, e1, e2);
    double x0 = px, x1 = px, y0 = py, y1 = py;
    bool partial = false;
    constexpr int k_rimPoints = 32;
    for (int k = 0; k < k_rimPoints; ++k) {
        const double phi = 2.0 * std::numbers::pi * k / k_rimPoints;
        const glm::dvec3 q = std::cos(R) * dir + std::sin(R) * (std::cos(phi) * e1 + std::sin(phi) * e2);
        double qx, qy;
        if (!pixelPoint(view, q, qx, qy)) {
            partial = true;
            continue;
        }
        x0 = std::min(x0, qx), x1 = std::max(x1, qx), y0 = std::min(y0, qy), y1 = std::max(y1, qy);
    }
    if (partial) {
        // Pixels per radian at the star, from two short steps: the rim's box if the scale held.
        constexpr double step = 1e-5;
        double scale = 0.0;
        for (const glm::dvec3& e : {e1, e2}) {
            double qx, qy;
            if (pixelPoint(view, std::cos(step) * dir + std::sin(step) * e, qx, qy))
                scale = std::max(scale, std::hypot(qx - px, qy - py) / step);
        }
        x0 = std::min(x0, px - R * scale), x1 = std::max(x1, px + R * scale);
        y0 = std::min(y0, py - R * scale), y1 = std::max(y1, py + R * scale);
    }
    // At most the image's own size beyond each edge: a linear view's rim near its plane's horizon
    // projects arbitrarily far.
    auto clampTo = [](double v, int lo, int hi) { return int(std::clamp(v, double(lo), double(hi))); };
    const int w = view.width, h = view.height;
    return {clampTo(std::floor(x0) - 1, -w, 2 * w), clampTo(std::floor(y0) - 1, -h, 2 * h),
            clampTo(std::ceil(x1) + 2, -w, 2 * w), clampTo(std::ceil(y1) + 2, -h, 2 * h)};
}

}  // namespace

std::vector<StarImage> starImages(const RenderScene& scene, const View& view, const MarchSettings& settings) {
    std::vector<StarImage> images(scene.stars.size());
    std::vector<char> drawn(scene.stars.size(), 0);
    const image::PixelRect writable{std::max(0, view.region.x0), std::max(0, view.region.y0),
                                    std::min(view.width, view.region.x1), std::min(view.height, view.region.y1)};
    tbb::parallel_for(std::size_t(0), scene.stars.size(), [&](std::size_t i) {
        const RenderStar& star = scene.stars[i];
        const glm::dvec3 toStar = star.position - view.camera.position;
        const double dist = glm::length(toStar);
        if (!(dist > 0.0)) return;
        const glm::dvec3 dir = toStar / dist;
        double px, py;
        if (!pixelPoint(view, dir, px, py)) return;
        const image::PixelRect box = footprint(view, dir, px, py);
        const image::PixelRect out{std::max(box.x0, writable.x0), std::max(box.y0, writable.y0),
                                   std::min(box.x1, writable.x1), std::min(box.y1, writable.y1)};
        if (out.empty()) return;

        // The core's width for the display pixel at the star (its solid angle's square root).
        const int sx = int(std::floor(px)), sy = int(std::floor(py));
        const double sigma = star_psf::starCoreSigma(std::sqrt(view.pixelSolidAngle(sx, sy)));

        // Pass over the footprint: the unnormalized shapes of the written pixels, and each shape's
        // sum weighted by solid angle (Σ G Ω, Σ H Ω) over every pixel of the footprint, those
        // past the image's edge or a fisheye's rim included where the view's mapping continues:
        // a star at the edge keeps the part of its light that falls inside, as it drifts out.
        const std::size_t w = std::size_t(out.x1 - out.x0), h = std::size_t(out.y1 - out.y0);
        std::vector<double> core(w * h, 0.0), halo(w * h, 0.0);
        // Rows in parallel, each with its own partial sums, added in row order afterwards (the
        // same result whatever the threads do).
        std::vector<double> rowCore(std::size_t(box.y1 - box.y0), 0.0), rowHalo(rowCore.size(), 0.0);
        tbb::parallel_for(box.y0, box.y1, [&](int y) {
            double cs = 0.0, hs = 0.0;
            for (int x = box.x0; x < box.x1; ++x) {
                const double u = 2.0 * (x + 0.5) / view.width - 1.0, v = 2.0 * (y + 0.5) / view.height - 1.0;
                glm::dvec3 pixelDir;
                if (!view.directionPastEdge(u, v, pixelDir)) continue;
                const double theta = angleBetween(pixelDir, dir);
                if (theta >= star_psf::k_starHaloRadius) continue;
                const double omega = view.pixelSolidAngle(x, y);
                // Beyond 9σ the core is below 3e-18 of its peak: not worth an exp.
                const double g = theta < 9.0 * sigma ? star_psf::starCoreShape(theta, sigma) : 0.0;
                const double hh = star_psf::starHaloShape(theta);
                cs += g * omega;
                hs += hh * omega;
                if (out.contains(x, y) && view.hasRay(u, v)) {
                    const std::size_t k = std::size_t(y - out.y0) * w + std::size_t(x - out.x0);
                    core[k] = g;
                    halo[k] = hh;
                }
            }
            rowCore[std::size_t(y - box.y0)] = cs;
            rowHalo[std::size_t(y - box.y0)] = hs;
        });
        double coreSum = 0.0, haloSum = 0.0;
        for (std::size_t r = 0; r < rowCore.size(); ++r) {
            coreSum += rowCore[r];
            haloSum += rowHalo[r];
        }
        if (!(coreSum > 0.0) || !(haloSum > 0.0)) return;

        // The flux at the camera, Φ_c / (4π d²) (paper 000 eq. 2), times the dust's transmittance
        // between the camera and the star (the interstellar offset included).
        const RaySample s = marchRayCpu(scene, 0, view.camera.position, toStar, dist, settings);
        const double d = std::max(dist, settings.minStarDistance);
        const double spread = 1.0 / (4.0 * std::numbers::pi * d * d);
        const double flux[3] = {star.luminosity.r * spread * s.transmittance.r,
                                star.luminosity.g * spread * s.transmittance.g,
                                star.luminosity.b * spread * s.transmittance.b};
        // L = F · ((1 − h) G / ΣGΩ + h H / ΣHΩ): Σ L Ω = F over the footprint by construction.
        const double hf = star_psf::k_starHaloFraction;
        const double coreWeight = (1.0 - hf) / coreSum, haloWeight = hf / haloSum;
        StarImage& img = images[i];
        img.rect = out;
        img.radiance.assign(w * h * 3, 0.0f);
        for (std::size_t k = 0; k < w * h; ++k) {
            const double p = coreWeight * core[k] + haloWeight * halo[k];
            for (std::size_t c = 0; c < 3; ++c) img.radiance[k * 3 + c] = float(flux[c] * p);
        }
        drawn[i] = 1;
    });
    std::vector<StarImage> result;
    for (std::size_t i = 0; i < images.size(); ++i)
        if (drawn[i]) result.push_back(std::move(images[i]));
    return result;
}

void addStarImages(const std::vector<StarImage>& stars, image::Image& img) {
    DD_CHECK(img.channelCount() >= 3);
    for (const StarImage& s : stars) {
        DD_CHECK(s.rect.x0 >= 0 && s.rect.y0 >= 0 && s.rect.x1 <= img.width && s.rect.y1 <= img.height);
        for (int y = s.rect.y0; y < s.rect.y1; ++y)
            for (int x = s.rect.x0; x < s.rect.x1; ++x)
                for (int c = 0; c < 3; ++c) img.at(x, y, std::size_t(c)) += s.at(x, y, c);
    }
}

void drawStarsCpu(const RenderScene& scene, const View& view, const MarchSettings& settings, image::Image& img) {
    addStarImages(starImages(scene, view, settings), img);
}

}  // namespace dustdome::render
