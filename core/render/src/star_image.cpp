#include "dustdome/render/star_image.h"

#include "dustdome/base/check.h"
#include "dustdome/render/cpu_renderer.h"

#include <tbb/parallel_for.h>

#include <glm/geometric.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <numbers>

namespace dustdome::render {

namespace star_psf {
using std::asin;
using std::exp;
using std::min;
using std::pow;
using std::sqrt;
#include "render/star_psf.glsl"
}  // namespace star_psf

StarPsfConstants starPsfConstants() {
    return {star_psf::k_starCoreSigma, star_psf::k_starPixelFilter, star_psf::k_starHaloFraction,
            star_psf::k_starHaloAlpha, star_psf::k_starHaloBeta,    star_psf::k_starHaloRadius};
}
double starPsfCoreSigma(double pixelAngle) {
    return star_psf::starCoreSigma(pixelAngle);
}
double starPsfCore(double theta, double sigma) {
    return star_psf::starCoreShape(theta, sigma);
}
double starPsfHalo(double theta) {
    return star_psf::starHaloShape(theta);
}

namespace {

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

// The pixels that directions within `radius` (≤ θ_max) of `dir` (which lands at (px, py)) can
// fall on: the bounding box of the cone's rim as the view projects it, widened by half a pixel. Where
// part of the rim is not shown (beyond a fisheye's field of view, behind a linear view's plane),
// the box the local scale at the star gives is added. The box may reach beyond the image: the
// normalization counts those pixels where the view's projection extends there.
image::PixelRect footprint(const View& view, const glm::dvec3& dir, double px, double py,
                           double radius) {
    // The whole glare's rim (the show's stars) by 32 points; a cut footprint's (the sky's, most of
    // them a few pixels) by 8; on the circumscribed polygon, radius / cos(π/k), which contains the
    // circle where the projection is locally linear.
    const bool whole = radius >= star_psf::k_starHaloRadius;
    const int k_rimPoints = whole ? 32 : 8;
    const double R = radius / std::cos(std::numbers::pi / k_rimPoints);
    glm::dvec3 e1, e2;
    perpendiculars(dir, e1, e2);
    double x0 = px, x1 = px, y0 = py, y1 = py;
    // The projection's linear part at the star, J = [∂p/∂e1 ∂p/∂e2] (pixels per radian, from two
    // short steps); false where a step is not shown.
    constexpr double step = 1e-5;
    double ax = 0.0, ay = 0.0, bx = 0.0, by = 0.0;
    const bool okA = pixelPoint(view, std::cos(step) * dir + std::sin(step) * e1, ax, ay);
    const bool okB = pixelPoint(view, std::cos(step) * dir + std::sin(step) * e2, bx, by);
    // The pixels whose centres (i + 0.5) lie within half a pixel of the box [x0, x1] (the margin
    // for the projection's curvature across the footprint, which moves the rim by far less): i from
    // ⌈x0 − 1⌉ to ⌊x1⌋. At most the image's own size beyond each edge: a linear view's rim near
    // its plane's horizon projects arbitrarily far.
    auto pixelBox = [&](double bx0, double by0, double bx1, double by1) {
        auto clampTo = [](double v, int lo, int hi) {
            return int(std::clamp(v, double(lo), double(hi)));
        };
        const int w = view.width, h = view.height;
        return image::PixelRect{clampTo(std::ceil(bx0 - 1.0), -w, 2 * w),
                                clampTo(std::ceil(by0 - 1.0), -h, 2 * h),
                                clampTo(std::floor(bx1) + 1, -w, 2 * w),
                                clampTo(std::floor(by1) + 1, -h, 2 * h)};
    };
    if (!whole && okA && okB && radius <= 0.01) {
        // A small cut footprint (most of the sky's, a few pixels): J maps the cone to an ellipse
        // whose bounding box has the half-widths radius · |J's rows|, exactly where the projection
        // is linear. Its curvature moves the rim by about ½ · scale · c · radius² = ½ · (the
        // half-width, ≤ 16 px) · c · (radius, ≤ 0.01), c the scale's relative change per radian:
        // 1/θ − cot θ ≤ 0.64 in a 180° dome's field (the equidistant fisheye's tangential scale
        // θ / sin θ), about 2 tan α ≤ 3.5 in a perspective view to 120°. At most 0.28 pixel,
        // inside the box's half-pixel margin. Three projections where the rim takes nine.
        const double hx = radius / step * std::hypot(ax - px, bx - px);
        const double hy = radius / step * std::hypot(ay - py, by - py);
        if (hx <= 16.0 && hy <= 16.0) return pixelBox(px - hx, py - hy, px + hx, py + hy);
    }
    bool partial = false;
    for (int k = 0; k < k_rimPoints; ++k) {
        const double phi = 2.0 * std::numbers::pi * k / k_rimPoints;
        const glm::dvec3 q =
            std::cos(R) * dir + std::sin(R) * (std::cos(phi) * e1 + std::sin(phi) * e2);
        double qx, qy;
        if (!pixelPoint(view, q, qx, qy)) {
            partial = true;
            continue;
        }
        x0 = std::min(x0, qx), x1 = std::max(x1, qx), y0 = std::min(y0, qy), y1 = std::max(y1, qy);
    }
    if (partial) {
        // Pixels per radian at the star, from the two short steps: the rim's box if the scale held.
        double scale = 0.0;
        if (okA) scale = std::max(scale, std::hypot(ax - px, ay - py) / step);
        if (okB) scale = std::max(scale, std::hypot(bx - px, by - py) / step);
        x0 = std::min(x0, px - R * scale), x1 = std::max(x1, px + R * scale);
        y0 = std::min(y0, py - R * scale), y1 = std::max(y1, py + R * scale);
    }
    return pixelBox(x0, y0, x1, y1);
}

// The glare's integral over the cap of angle θ, C(θ) = 2π ∫₀^θ H(t) sin t dt (dΩ = 2π sin t dt),
// tabulated at k_haloNodes + 1 equal steps of θ to θ_max (Simpson's rule on each step), with H at
// the nodes (H decreases monotonically: the Moffat profile times a decreasing taper).
struct HaloTable {
    static constexpr int k_haloNodes = 4096;
    std::vector<double> theta, shape, cumulative;
    HaloTable() : theta(k_haloNodes + 1), shape(k_haloNodes + 1), cumulative(k_haloNodes + 1, 0.0) {
        const double R = star_psf::k_starHaloRadius, dt = R / k_haloNodes;
        auto f = [](double t) {
            return 2.0 * std::numbers::pi * star_psf::starHaloShape(t) * std::sin(t);
        };
        for (int k = 0; k <= k_haloNodes; ++k) {
            theta[std::size_t(k)] = k * dt;
            shape[std::size_t(k)] = star_psf::starHaloShape(k * dt);
            if (k > 0) {
                const double t0 = (k - 1) * dt, t1 = k * dt;
                cumulative[std::size_t(k)] = cumulative[std::size_t(k - 1)] +
                                             dt / 6.0 * (f(t0) + 4.0 * f(0.5 * (t0 + t1)) + f(t1));
            }
        }
        shape.back() = 0.0;  // the taper's zero at θ_max
    }
    double total() const { return cumulative.back(); }
    // C(θ), linear between the nodes.
    double integral(double t) const {
        if (t >= theta.back()) return total();
        const double s = t / theta[1];
        const std::size_t k = std::size_t(s);
        return cumulative[k] + (s - double(k)) * (cumulative[k + 1] - cumulative[k]);
    }
};

const HaloTable& haloTable() {
    static const HaloTable table;
    return table;
}

}  // namespace

double pointHaloRadius(double flux, double minRadiance) {
    if (!(minRadiance > 0.0)) return star_psf::k_starHaloRadius;
    if (!(flux > 0.0)) return 0.0;
    // The glare's radiance at θ, h F H(θ) / ∫H dΩ (star_psf.glsl), is minRadiance where H(θ) is:
    const HaloTable& t = haloTable();
    const double target = minRadiance * t.total() / (star_psf::k_starHaloFraction * flux);
    if (target >= 1.0) return 0.0;
    // The first node where H has fallen to the target (H decreases along the table).
    const auto it =
        std::lower_bound(t.shape.begin(), t.shape.end(), target, std::greater<double>());
    if (it == t.shape.end()) return star_psf::k_starHaloRadius;
    const std::size_t k = std::size_t(it - t.shape.begin());
    if (k == 0) return 0.0;
    // The node past the crossing: the cut is never inside the radius where H ≥ target.
    return t.theta[k];
}

double pointCoreRadius(double flux, double sigma, double minRadiance) {
    if (!(minRadiance > 0.0)) return 9.0 * sigma;
    // The core's peak radiance (1 − h) F / (2πσ²) (a Gaussian's ∫G dΩ = 2πσ² for σ ≪ 1), and
    // (1 − h) F G(θ) / (2πσ²) = minRadiance at θ = σ √(2 ln(peak / minRadiance)).
    const double peak =
        (1.0 - star_psf::k_starHaloFraction) * flux / (2.0 * std::numbers::pi * sigma * sigma);
    const double ratio = peak / minRadiance;
    if (!(ratio > std::exp(4.5))) return 3.0 * sigma;
    return std::clamp(sigma * std::sqrt(2.0 * std::log(ratio)), 3.0 * sigma, 9.0 * sigma);
}

bool pointSetup(const View& view, const glm::dvec3& dir, const optics::Rgb& flux,
                const PointFootprint& options, PointSetup& setup) {
    double px, py;
    if (!pixelPoint(view, dir, px, py)) return false;
    const image::PixelRect writable{std::max(0, view.region.x0), std::max(0, view.region.y0),
                                    std::min(view.width, view.region.x1),
                                    std::min(view.height, view.region.y1)};

    // The core's width for the display pixel at the star (its solid angle's square root), and how
    // far each part is drawn.
    const int sx = int(std::floor(px)), sy = int(std::floor(py));
    setup.px = px;
    setup.py = py;
    setup.sigma = star_psf::starCoreSigma(std::sqrt(view.pixelSolidAngle(sx, sy)));
    setup.brightest = std::max({flux.r, flux.g, flux.b});
    setup.haloRadius = pointHaloRadius(setup.brightest, options.minRadiance);
    setup.coreRadius = pointCoreRadius(setup.brightest, setup.sigma, options.minRadiance);
    setup.radius = std::max(setup.haloRadius, setup.coreRadius);
    // The glare's integral beyond its cut (0 for the whole glare).
    if (setup.haloRadius < star_psf::k_starHaloRadius) {
        const HaloTable& t = haloTable();
        setup.tail = t.total() - t.integral(setup.haloRadius);
    } else {
        setup.tail = 0.0;
    }
    // The glare ceiling (PointFootprint::glareCeiling): the glare's level at most
    // k_glarePeakOverCeiling M at its centre (H(0) = 1), so that the shoulder flattens it only
    // within ~0.6° and its Moffat wing falls off smoothly beyond, rather than holding M out to the
    // taper's edge at θ_max (a disc with a rim); then the shoulder, per pixel.
    setup.glareCeiling = options.glareCeiling > 0.0 ? options.glareCeiling : 0.0;
    setup.glareCap = setup.glareCeiling > 0.0 ? k_glarePeakOverCeiling * setup.glareCeiling / setup.brightest : 0.0;

    // A linear view's star far off its axis (toward 90°, where its projection runs off to
    // infinity) gets a footprint box clamped to three times the image each way, 5760 × 3240
    // pixels for a 1920 × 1080 image, though no written pixel is within its radius: shown where
    // no pixel of the region can be. The region's directions lie within δ of the direction c
    // through its centre, δ the largest angle to its corners (the angle from c is quasi-convex
    // where below 90°: its sublevel sets are caps, convex, so its largest value over the
    // region's spherical rectangle is at a corner), so a star more than δ + radius from c
    // draws nothing, and is left out (the same image, without the box's pixels).
    if (!view.rays && !writable.empty()) {
        auto through = [&](double x, double y) {
            return glm::normalize(view.rayBasis * glm::dvec3(2.0 * x / view.width - 1.0, 2.0 * y / view.height - 1.0, 1.0));
        };
        const glm::dvec3 c = through(0.5 * (writable.x0 + writable.x1), 0.5 * (writable.y0 + writable.y1));
        double delta = 0.0;
        for (const double x : {double(writable.x0), double(writable.x1)})
            for (const double y : {double(writable.y0), double(writable.y1)})
                delta = std::max(delta, star_psf::starAngleFromChord(glm::length(through(x, y) - c)));
        if (delta < 0.5 * std::numbers::pi &&
            star_psf::starAngleFromChord(glm::length(dir - c)) > delta + setup.radius + 1e-9)
            return false;
    }
    setup.box = footprint(view, dir, px, py, setup.radius);
    setup.out = {std::max(setup.box.x0, writable.x0), std::max(setup.box.y0, writable.y0),
                 std::min(setup.box.x1, writable.x1), std::min(setup.box.y1, writable.y1)};
    // Pixels are compared with the star where the view's mapping gives them: in the basis frame
    // of a ray generator (rayBasis a rotation there, so angles are the world's), without turning
    // each pixel to the world; a linear view's in the world.
    setup.target = view.rays ? glm::transpose(view.rayBasis) * dir : dir;
    return !setup.out.empty();
}

bool pointImage(const View& view, const glm::dvec3& dir, const optics::Rgb& flux,
                const PointFootprint& options, StarImage& result) {
    PointSetup setup;
    if (!pointSetup(view, dir, flux, options, setup)) return false;
    const image::PixelRect &box = setup.box, &out = setup.out;
    const double sigma = setup.sigma, coreRadius = setup.coreRadius,
                 haloRadius = setup.haloRadius, radius = setup.radius;
    // Slightly below cos(radius): the rejection never drops a pixel the angle would keep.
    const double cosRadius = std::cos(radius) - 1e-12;

    // Pass over the footprint: the unnormalized shapes of the written pixels, and each shape's
    // sum weighted by solid angle (Σ G Ω, Σ H Ω) over every pixel of the footprint, those
    // past the image's edge or a fisheye's rim included where the view's mapping continues:
    // a star at the edge keeps the part of its light that falls inside, as it drifts out.
    const std::size_t w = std::size_t(out.x1 - out.x0), h = std::size_t(out.y1 - out.y0);
    // A small footprint is drawn by this thread alone, in scratch kept per thread (the sky draws
    // tens of thousands of them); a large one by rows in parallel, in its own buffers (a thread
    // waiting on its rows may run another star's drawing meanwhile).
    struct Scratch {
        std::vector<double> core, halo, rowCore, rowHalo;
    };
    const bool serial = std::size_t(box.x1 - box.x0) * std::size_t(box.y1 - box.y0) <= 4096;
    thread_local Scratch perThread;
    Scratch own;
    Scratch& buffers = serial ? perThread : own;
    std::vector<double>&core = buffers.core, &halo = buffers.halo, &rowCore = buffers.rowCore,
    &rowHalo = buffers.rowHalo;
    core.assign(w * h, 0.0);
    halo.assign(w * h, 0.0);
    // Rows (in parallel for a large footprint), each with its own partial sums, added in row order
    // afterwards (the same result whatever the threads do).
    rowCore.assign(std::size_t(box.y1 - box.y0), 0.0);
    rowHalo.assign(rowCore.size(), 0.0);
    const RayGenerator* rays = view.rays.get();
    const glm::dvec3 target = setup.target;
    const double du = 2.0 / view.width, dv = 2.0 / view.height;
    auto row = [&](int y) {
        double cs = 0.0, hs = 0.0;
        const double v = (y + 0.5) * dv - 1.0;
        for (int x = box.x0; x < box.x1; ++x) {
            const double u = (x + 0.5) * du - 1.0;
            glm::dvec3 pixelDir;
            if (rays) {
                if (!rays->directionPastEdge(u, v, pixelDir)) continue;
            } else {
                pixelDir = glm::normalize(view.rayBasis * glm::dvec3(u, v, 1.0));
            }
            if (glm::dot(pixelDir, target) <= cosRadius) continue;  // cheap rejection first
            const double theta = star_psf::starAngleFromChord(glm::length(pixelDir - target));
            if (theta >= radius) continue;
            const double omega = view.pixelSolidAngle(x, y);
            const double g = theta < coreRadius ? star_psf::starCoreShape(theta, sigma) : 0.0;
            const double hh = theta < haloRadius ? star_psf::starHaloShape(theta) : 0.0;
            cs += g * omega;
            hs += hh * omega;
            if (out.contains(x, y) && (!rays || rays->hasRay(u, v))) {
                const std::size_t k = std::size_t(y - out.y0) * w + std::size_t(x - out.x0);
                core[k] = g;
                halo[k] = hh;
            }
        }
        rowCore[std::size_t(y - box.y0)] = cs;
        rowHalo[std::size_t(y - box.y0)] = hs;
    };
    if (serial)
        for (int y = box.y0; y < box.y1; ++y) row(y);
    else
        tbb::parallel_for(box.y0, box.y1, row);
    double coreSum = 0.0, haloSum = 0.0;
    for (std::size_t r = 0; r < rowCore.size(); ++r) {
        coreSum += rowCore[r];
        haloSum += rowHalo[r];
    }

    // L = F · (x G + y H), the parts' weights x, y from the sums (star_psf.glsl's
    // starPartWeights: the normalization, the glare's tail, and its cap under a ceiling).
    const glm::dvec2 weights = star_psf::starPartWeights(coreSum, haloSum, setup.tail, setup.glareCap);
    double coreWeight = weights.x;
    const double haloWeight = weights.y;
    if (!(coreWeight > 0.0)) return false;
    // The glare's soft ceiling (PointFootprint::glareCeiling): each written pixel's glare scaled
    // by s = M (1 − e^(−L/M)) / L of its brightest channel L (starGlareShoulder), and the flux it
    // loses, summed by solid angle, moved into the core, so that Σ L Ω = F still holds.
    std::vector<double>& scale = buffers.rowCore;  // reused: the row sums are spent
    scale.assign(w * h, 1.0);
    if (setup.glareCeiling > 0.0) {
        const double M = setup.glareCeiling;
        double lost = 0.0;
        for (std::size_t k = 0; k < w * h; ++k) {
            scale[k] = star_psf::starGlareShoulder(haloWeight * halo[k] * setup.brightest, M);
            if (scale[k] == 1.0) continue;
            const int x = out.x0 + int(k % w), y = out.y0 + int(k / w);
            lost += (1.0 - scale[k]) * haloWeight * halo[k] * view.pixelSolidAngle(x, y);
        }
        coreWeight += lost / coreSum;
    }
    const double f[3] = {flux.r, flux.g, flux.b};
    result.rect = out;
    result.radiance.resize(w * h * 3);  // every value written below
    for (std::size_t k = 0; k < w * h; ++k) {
        const double p = coreWeight * core[k] + scale[k] * haloWeight * halo[k];
        for (std::size_t c = 0; c < 3; ++c) result.radiance[k * 3 + c] = float(f[c] * p);
    }
    return true;
}

std::vector<PointSource> starPoints(const RenderScene& scene, const View& view,
                                    const MarchSettings& settings, double glareCeiling) {
    std::vector<PointSource> points(scene.stars.size());
    std::vector<char> shown(scene.stars.size(), 0);
    tbb::parallel_for(std::size_t(0), scene.stars.size(), [&](std::size_t i) {
        const RenderStar& star = scene.stars[i];
        const glm::dvec3 toStar = star.position - view.camera.position;
        const double dist = glm::length(toStar);
        if (!(dist > 0.0)) return;
        const glm::dvec3 dir = toStar / dist;
        double px, py;
        if (!pixelPoint(view, dir, px, py)) return;
        // The flux at the camera, Φ_c / (4π d²) (paper 000 eq. 2), times the dust's transmittance
        // between the camera and the star (the interstellar offset included).
        const RaySample s = marchRayCpu(scene, 0, view.camera.position, toStar, dist, settings);
        const double d = std::max(dist, settings.minStarDistance);
        const double spread = 1.0 / (4.0 * std::numbers::pi * d * d);
        // The show's stars: their whole glare (minRadiance 0), under the frame's ceiling.
        points[i] = {dir,
                     {star.luminosity.r * spread * s.transmittance.r,
                      star.luminosity.g * spread * s.transmittance.g,
                      star.luminosity.b * spread * s.transmittance.b},
                     {0.0, glareCeiling}};
        shown[i] = 1;
    });
    std::vector<PointSource> result;
    for (std::size_t i = 0; i < points.size(); ++i)
        if (shown[i]) result.push_back(points[i]);
    return result;
}

std::vector<StarImage> starImages(const RenderScene& scene, const View& view,
                                  const MarchSettings& settings, double glareCeiling) {
    const std::vector<PointSource> points = starPoints(scene, view, settings, glareCeiling);
    std::vector<StarImage> images(points.size());
    std::vector<char> drawn(points.size(), 0);
    tbb::parallel_for(std::size_t(0), points.size(), [&](std::size_t i) {
        const PointSource& p = points[i];
        drawn[i] = pointImage(view, p.direction, p.flux, p.footprint, images[i]) ? 1 : 0;
    });
    std::vector<StarImage> result;
    for (std::size_t i = 0; i < images.size(); ++i)
        if (drawn[i]) result.push_back(std::move(images[i]));
    return result;
}

void forEachStarRow(std::span<const StarImage> stars,
                    const std::function<void(const StarImage&, int y)>& add) {
    int y0 = std::numeric_limits<int>::max(), y1 = std::numeric_limits<int>::min();
    for (const StarImage& s : stars)
        if (!s.rect.empty()) y0 = std::min(y0, s.rect.y0), y1 = std::max(y1, s.rect.y1);
    if (y0 >= y1) return;
    // Bands of 8 rows: a star of the sky spans a few, so most of a band's stars are its own. Each
    // band's list of the images that reach it, in the images' order (one pass over them).
    constexpr int k_band = 8;
    const int bands = (y1 - y0 + k_band - 1) / k_band;
    std::vector<std::vector<std::uint32_t>> inBand(static_cast<std::size_t>(bands));
    for (std::size_t i = 0; i < stars.size(); ++i) {
        const image::PixelRect& r = stars[i].rect;
        if (r.empty()) continue;
        for (int b = (r.y0 - y0) / k_band; b <= (r.y1 - 1 - y0) / k_band; ++b)
            inBand[std::size_t(b)].push_back(std::uint32_t(i));
    }
    tbb::parallel_for(0, bands, [&](int b) {
        const int yb = y0 + b * k_band, ye = std::min(y1, yb + k_band);
        for (const std::uint32_t i : inBand[std::size_t(b)]) {
            const StarImage& s = stars[i];
            for (int y = std::max(yb, s.rect.y0); y < std::min(ye, s.rect.y1); ++y) add(s, y);
        }
    });
}

void addStarImages(std::span<const StarImage> stars, image::Image& img) {
    DD_CHECK(img.channelCount() >= 3);
    for (const StarImage& s : stars)
        DD_CHECK(s.rect.empty() || (s.rect.x0 >= 0 && s.rect.y0 >= 0 && s.rect.x1 <= img.width &&
                                    s.rect.y1 <= img.height));
    const std::size_t channels = img.channelCount();
    forEachStarRow(stars, [&](const StarImage& s, int y) {
        // The row's pixels are contiguous in both.
        const float* from = &s.radiance[s.index(s.rect.x0, y, 0)];
        float* to = &img.at(s.rect.x0, y, 0);
        const std::size_t w = std::size_t(s.rect.x1 - s.rect.x0);
        if (channels == 3) {
            for (std::size_t k = 0; k < 3 * w; ++k) to[k] += from[k];
        } else {
            for (std::size_t x = 0; x < w; ++x)
                for (std::size_t c = 0; c < 3; ++c) to[x * channels + c] += from[x * 3 + c];
        }
    });
}

void drawStarsCpu(const RenderScene& scene, const View& view, const MarchSettings& settings,
                  image::Image& img) {
    addStarImages(starImages(scene, view, settings), img);
}

}  // namespace dustdome::render
