#include "dustdome/render/cpu_renderer.h"

#include "dustdome/render/channel_table.h"
#include "march_shared.h"

#include "dustdome/base/check.h"
#include "dustdome/base/error.h"

#include <tbb/parallel_for.h>

#include <glm/geometric.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

namespace dustdome::render {

namespace {

using Channels = std::array<double, 3>;  // R, G, B = Johnson R, V, B

Channels toChannels(const optics::Rgb& c) { return {c.r, c.g, c.b}; }

static_assert(march::k_voxelSphereRadius == optics::k_voxelSphereRadius,
              "march_shared.glsl's voxel sphere must be the scattering table's");

}  // namespace

RaySample marchRayCpu(const RenderScene& scene, int level, const glm::dvec3& origin,
                      const glm::dvec3& direction, double maxDistance,
                      const MarchSettings& settings) {
    const volumes::DustGrid& dust = scene.dust->level(level);
    const RenderOptics& o = scene.optics;
    const Channels k = toChannels(o.extinctionRatio);
    const double a = std::max(o.albedo, march::k_minAlbedo);
    // The march stops once every channel's transmittance is below settings.minTransmittance, at
    // this V-band depth along the ray (march_shared.glsl, as the GPU).
    const double stopDepth = march::terminationDepth(
        settings.minTransmittance, glm::dvec3(k[0], k[1], k[2]), o.albedo, o.interstellarDepthV);
    double depth = 0.0;
    RaySample out;
    Channels radiance{}, transmittance{};
    for (int c = 0; c < 3; ++c) transmittance[std::size_t(c)] = std::exp(-k[std::size_t(c)] * o.interstellarDepthV);
    const Channels entry = transmittance;

    double t0, t1;
    const glm::dvec3 d = glm::normalize(direction);
    if (dust.box().clipRay(origin, d, t0, t1)) {
        t1 = std::min(t1, maxDistance);
        const double l = dust.voxelLength();
        // The voxel sphere of equal volume (DESIGN.md): R = l (3/4π)^{1/3}; the mean of 1/r²
        // over it, 3/R², is the flux factor for the voxel containing a star.
        const double R = march::k_voxelSphereRadius * l;
        const int steps = std::max(1, int(std::ceil((t1 - t0) / (settings.stepVoxels * l))));
        const double ds = (t1 - t0) / steps;
        for (int i = 0; i < steps; ++i) {
            const glm::dvec3 x = origin + d * (t0 + (i + 0.5) * ds);
            const double sigma = o.densityScale * double(dust.sample(x));  // V-band τ_sct per pc
            Channels emitted{}, scattered{};
            if (scene.emission) {
                const glm::vec3 e = scene.emission->sample(x);
                emitted = {o.emissionScale.r * double(e.x), o.emissionScale.g * double(e.y),
                           o.emissionScale.b * double(e.z)};
            }
            if (sigma > 0.0) {
                for (const RenderStar& star : scene.stars) {
                    const glm::dvec3 toSample = x - star.position;
                    const double r2 = glm::dot(toSample, toSample);
                    const double invR2 = march::starInverseSquare(r2, R);
                    // μ: starlight's direction of travel (star → sample) against the direction
                    // from the sample to the camera (DESIGN.md); +1 is forward scattering.
                    const double mu = r2 > 0.0 ? glm::dot(toSample, -d) / std::sqrt(r2) : 0.0;
                    // The table's voxel is lit on its surface (paper 000 appendix), so the depth
                    // that dims its light stops at the voxel sphere's surface: the grid's depth
                    // to the centre, less the sample's own dust over the radius R.
                    const double tauPath = std::max(
                        0.0, o.densityScale * double(star.illumination->level(level).sample(x)) -
                                 sigma * R);
                    const Channels phi = toChannels(star.luminosity);
                    for (std::size_t c = 0; c < 3; ++c) {
                        // Paper 000 eq. 2, DESIGN.md: F_c = Φ_c/(4π r²) exp(−k_c τ_path / a).
                        const double flux = phi[c] * invR2 / (4.0 * std::numbers::pi) *
                                            std::exp(-k[c] * tauPath / a);
                        // S(τ_c, μ) per voxel length (DESIGN.md "Table normalization").
                        const double S = o.channelTable ? o.channelTable->lookup(sigma * l, mu, int(c))
                                                        : o.table->lookup(k[c] * sigma * l, mu);
                        scattered[c] += S / l * flux;
                    }
                }
            }
            // The table's S already includes the voxel's self-shielding on the way out, so the
            // scattered light is dimmed by the dust in front of the voxel sphere only: the
            // transmittance at t − R, the last R taken at the sample's density (exact for uniform
            // dust), never more than at the box's entry. Emission is a plain emissivity.
            const double inside = std::min(R, (i + 0.5) * ds);
            for (std::size_t c = 0; c < 3; ++c) {
                const double kappa = k[c] * sigma / a;  // extinction per pc, τ_opt = τ_sct/a
                const double attenuation = std::exp(-kappa * ds);
                // A transmittance that has underflowed to 0 stays 0 (not 0 · Inf for τ ≳ 1e3 per voxel).
                const double front = transmittance[c] > 0.0
                    ? std::min(transmittance[c] * std::exp(kappa * (inside - 0.5 * ds)), entry[c]) : 0.0;
                // Emission constant over the step, integrated exactly: ∫ e^{-κs} ds.
                const double weight = march::emissionStepWeight(kappa, ds);
                radiance[c] += front * scattered[c] * ds + transmittance[c] * emitted[c] * weight;
                transmittance[c] *= attenuation;
            }
            depth += sigma * ds;
            if (depth > stopDepth) {
                transmittance = {0.0, 0.0, 0.0};
                break;
            }
        }
    }
    out.radiance = {radiance[0], radiance[1], radiance[2]};
    out.transmittance = {transmittance[0], transmittance[1], transmittance[2]};
    return out;
}

namespace {

image::Image renderLevel(const RenderScene& scene, const View& view, int level,
                         const MarchSettings& settings, image::Image* transmittance) {
    image::Image img(view.width, view.height, {"R", "G", "B"});
    if (transmittance) *transmittance = image::Image(view.width, view.height, {"R", "G", "B"});
    const image::PixelRect r = view.region;
    tbb::parallel_for(r.y0, r.y1, [&](int y) {
        for (int x = r.x0; x < r.x1; ++x) {
            const double u = 2.0 * (x + 0.5) / view.width - 1.0;
            const double v = 2.0 * (y + 0.5) / view.height - 1.0;
            if (!view.hasRay(u, v)) continue;  // outside a fisheye: black, nothing seen through
            const RaySample s = marchRayCpu(scene, level, view.camera.position, view.direction(u, v),
                                            std::numeric_limits<double>::infinity(), settings);
            img.at(x, y, 0) = float(s.radiance.r);
            img.at(x, y, 1) = float(s.radiance.g);
            img.at(x, y, 2) = float(s.radiance.b);
            if (transmittance) {
                transmittance->at(x, y, 0) = float(s.transmittance.r);
                transmittance->at(x, y, 1) = float(s.transmittance.g);
                transmittance->at(x, y, 2) = float(s.transmittance.b);
            }
        }
    });
    return img;
}

// 2x2 box filter to ceil(W/2) x ceil(H/2); a missing column or row at an odd edge repeats.
image::Image down(const image::Image& in) {
    image::Image out((in.width + 1) / 2, (in.height + 1) / 2, in.channels);
    for (int y = 0; y < out.height; ++y)
        for (int x = 0; x < out.width; ++x)
            for (std::size_t c = 0; c < in.channelCount(); ++c) {
                float s = 0.0f;
                for (int dy = 0; dy < 2; ++dy)
                    for (int dx = 0; dx < 2; ++dx)
                        s += in.at(std::min(2 * x + dx, in.width - 1), std::min(2 * y + dy, in.height - 1), c);
                out.at(x, y, c) = 0.25f * s;
            }
    return out;
}

// Bilinear up-sampling to w x h, texel centres aligned (coarse texel i covers fine 2i, 2i+1).
image::Image up(const image::Image& in, int w, int h) {
    image::Image out(w, h, in.channels);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const double fx = std::clamp((x + 0.5) / 2.0 - 0.5, 0.0, double(in.width - 1));
            const double fy = std::clamp((y + 0.5) / 2.0 - 0.5, 0.0, double(in.height - 1));
            const int x0 = int(fx), y0 = int(fy);
            const int x1 = std::min(x0 + 1, in.width - 1), y1 = std::min(y0 + 1, in.height - 1);
            const float wx = float(fx - x0), wy = float(fy - y0);
            for (std::size_t c = 0; c < in.channelCount(); ++c) {
                const float top = in.at(x0, y0, c) * (1 - wx) + in.at(x1, y0, c) * wx;
                const float bottom = in.at(x0, y1, c) * (1 - wx) + in.at(x1, y1, c) * wx;
                out.at(x, y, c) = top * (1 - wy) + bottom * wy;
            }
        }
    return out;
}

}  // namespace

image::Image combineMultires(const std::vector<image::Image>& levels) {
    DD_CHECK(!levels.empty());
    image::Image accumulated;  // D, at the resolution of the level above the current one
    for (std::size_t j = levels.size() - 1; j >= 1; --j) {
        const image::Image& fine = levels[j - 1];
        image::Image diff = down(fine);  // Ī_j
        DD_CHECK(diff.width == levels[j].width && diff.height == levels[j].height);
        for (std::size_t i = 0; i < diff.pixels.size(); ++i) {
            // ΔI_j = max(0, I_j − Ī_j): multiple scattering only adds light (paper 000 §4.2).
            float d = std::max(0.0f, levels[j].pixels[i] - diff.pixels[i]);
            if (!accumulated.pixels.empty()) d += accumulated.pixels[i];
            diff.pixels[i] = d;
        }
        accumulated = up(diff, fine.width, fine.height);
    }
    image::Image result = levels[0];
    if (!accumulated.pixels.empty())
        for (std::size_t i = 0; i < result.pixels.size(); ++i) result.pixels[i] += accumulated.pixels[i];
    return result;
}

void drawStarsCpu(const RenderScene& scene, const View& view, const MarchSettings& settings,
                  image::Image& img) {
    // A Gaussian footprint of σ = 0.6 pixel, normalized analytically (2πσ² pixels times the
    // pixel's solid angle at the star), so a footprint split between cube faces keeps its energy.
    constexpr double sigma = 0.6;
    for (const RenderStar& star : scene.stars) {
        const glm::dvec3 toStar = star.position - view.camera.position;
        const double dist = glm::length(toStar);
        double u, v;
        if (!(dist > 0.0) || !view.project(toStar, u, v)) continue;
        const double px = (u + 1.0) * 0.5 * view.width, py = (v + 1.0) * 0.5 * view.height;
        if (px < -3 || py < -3 || px > view.width + 3 || py > view.height + 3) continue;
        // Dust between camera and star (level 0), plus the interstellar offset.
        const RaySample s = marchRayCpu(scene, 0, view.camera.position, toStar, dist, settings);
        const double d = std::max(dist, settings.minStarDistance);
        const Channels phi = toChannels(star.luminosity), T = toChannels(s.transmittance);
        const int cx = int(std::floor(px)), cy = int(std::floor(py));
        const double omega = view.pixelSolidAngle(std::clamp(cx, 0, view.width - 1), std::clamp(cy, 0, view.height - 1));
        for (int y = cy - 3; y <= cy + 3; ++y)
            for (int x = cx - 3; x <= cx + 3; ++x) {
                if (x < view.region.x0 || y < view.region.y0 || x >= view.region.x1 || y >= view.region.y1) continue;
                const double dx = x + 0.5 - px, dy = y + 0.5 - py;
                const double w = std::exp(-(dx * dx + dy * dy) / (2 * sigma * sigma)) /
                                 (2 * std::numbers::pi * sigma * sigma * omega);
                for (std::size_t c = 0; c < 3; ++c) {
                    const double flux = phi[c] / (4.0 * std::numbers::pi * d * d) * T[c];
                    img.at(x, y, c) += float(flux * w);
                }
            }
    }
}

image::Image renderCpu(const RenderScene& scene, const View& view, const MarchSettings& settings) {
    scene.validate();
    const int levels = std::min(settings.multiresLevels, scene.dust->levelCount() - 1);
    if (settings.multiresLevels > levels)
        throw Error("render: " + std::to_string(settings.multiresLevels) +
                    " multires levels asked for, but the dust pyramid has only " +
                    std::to_string(scene.dust->levelCount() - 1) + " coarser levels");
    std::vector<image::Image> images;
    image::Image transmittance;
    for (int i = 0; i <= levels; ++i)
        images.push_back(renderLevel(scene, levelView(view, i), i, settings,
                                     i == 0 && scene.background ? &transmittance : nullptr));
    image::Image img = combineMultires(images);
    if (scene.background) compositeBackground(scene, view, transmittance, img);
    if (settings.drawStars) drawStarsCpu(scene, view, settings, img);
    return img;
}

optics::Rgb sampleBackground(const image::Image& bg, const glm::dvec3& direction) {
    const glm::dvec3 d = glm::normalize(direction);
    // Texel centres at ((i + 0.5)/W, (j + 0.5)/H), as a GL_LINEAR texture with REPEAT in u.
    const double u = 0.5 + std::atan2(d.x, -d.z) / (2.0 * std::numbers::pi);
    const double v = std::acos(std::clamp(d.y, -1.0, 1.0)) / std::numbers::pi;
    const double x = u * bg.width - 0.5, y = std::clamp(v * bg.height - 0.5, 0.0, double(bg.height - 1));
    const int x0 = int(std::floor(x)), y0 = int(y);
    const double fx = x - x0, fy = y - y0;
    const int y1 = std::min(y0 + 1, bg.height - 1);
    auto wrap = [&](int i) { return ((i % bg.width) + bg.width) % bg.width; };
    double c[3];
    for (std::size_t k = 0; k < 3; ++k) {
        const double top = (1 - fx) * double(bg.at(wrap(x0), y0, k)) + fx * double(bg.at(wrap(x0 + 1), y0, k));
        const double bottom = (1 - fx) * double(bg.at(wrap(x0), y1, k)) + fx * double(bg.at(wrap(x0 + 1), y1, k));
        c[k] = (1 - fy) * top + fy * bottom;
    }
    return {c[0], c[1], c[2]};
}

void compositeBackground(const RenderScene& scene, const View& view,
                         const image::Image& transmittance, image::Image& img) {
    DD_CHECK(scene.background && scene.background->channelCount() >= 3);
    const image::PixelRect r = view.region;
    tbb::parallel_for(r.y0, r.y1, [&](int y) {
        for (int x = r.x0; x < r.x1; ++x) {
            const double u = 2.0 * (x + 0.5) / view.width - 1.0;
            const double v = 2.0 * (y + 0.5) / view.height - 1.0;
            if (!view.hasRay(u, v)) continue;
            const optics::Rgb b = sampleBackground(*scene.background, view.direction(u, v));
            img.at(x, y, 0) += float(b.r * double(transmittance.at(x, y, 0)));
            img.at(x, y, 1) += float(b.g * double(transmittance.at(x, y, 1)));
            img.at(x, y, 2) += float(b.b * double(transmittance.at(x, y, 2)));
        }
    });
}

}  // namespace dustdome::render
