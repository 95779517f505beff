#include "dustdome/render/cpu_renderer.h"

#include "dustdome/render/channel_table.h"
#include "dustdome/render/gpu_renderer.h"
#include "dustdome/render/multiple_scattering.h"
#include "lit_volume.h"
#include "march_shared.h"

#include "dustdome/base/check.h"
#include "dustdome/base/error.h"

#include <tbb/parallel_for.h>

#include <glm/geometric.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <optional>

namespace dustdome::render {

namespace {

using Channels = std::array<double, 3>;  // R, G, B = Johnson R, V, B

Channels toChannels(const optics::Rgb& c) { return {c.r, c.g, c.b}; }

static_assert(march::k_voxelSphereRadius == optics::k_voxelSphereRadius,
              "march_shared.glsl's voxel sphere must be the scattering table's");

}  // namespace

namespace {

// The lit volume of one level and pass on the CPU: bake.comp's twin, in double, each value then
// rounded to the float the GPU stores. rgb: log Ĵ − logScale, a: σ.
struct LitGrid {
    volumes::Grid<glm::vec4> values;
    LitScales scales;
    Channels saturation{};  // β k_c l per unit σ (litSaturation)
};

// T_c(τ_V, μ), the table the march reads: the GPU's resampled one when the scene carries it
// (tests), else the exact one.
double tableValue(const RenderOptics& o, const Channels& k, double tauV, double mu, std::size_t c) {
    return o.channelTable ? o.channelTable->lookup(tauV, mu, int(c)) : o.table->lookup(k[c] * tauV, mu);
}

// Half a row of the GPU's table, below which T/τ_V is its thin limit (bake.comp); with the exact
// table the first row's linear part gives the same limit at any small τ.
double thinTau(const RenderOptics& o) { return o.channelTable ? 0.5 * o.channelTable->step : 1e-9; }

// The largest value the bake stores before its scale, as GpuRenderer computes it (litScales).
double storedRatio(const RenderOptics& o, const Channels& k, double beta) {
    return o.channelTable ? maxStoredRatio(*o.channelTable, beta, k) : maxStoredRatio(*o.table, beta, k);
}

// One star's single-scattered light at x per unit length (DESIGN.md "Illumination"; the CPU
// twin of star_light.glsl without the front transmittance): S(τ, μ)/l · Φ_c/(4π r²) ·
// exp(−k_c τ_path / a), with the table row at tableTau (the sample's σ l, or bake.comp's floor)
// and the star's depth cut at the voxel sphere's surface by sigma. ds: the march's step centred
// on x, over which 1/r² and μ are integrated near the star (march_shared.glsl
// starStepSubsamples; the mean over the step), or 0 for the value at the point x (the bake's).
Channels starSource(const RenderScene& scene, const RenderStar& star, int level, const glm::dvec3& x,
                    const glm::dvec3& d, double ds, double sigma, double tableTau, double R, double l,
                    const Channels& k, double a) {
    const RenderOptics& o = scene.optics;
    // The table's voxel is lit on its surface (paper 000 appendix), so the depth that dims its
    // light stops at the voxel sphere's surface: the grid's depth to the centre, less the
    // sample's own dust over the radius R.
    const double tauPath =
        std::max(0.0, o.densityScale * double(star.illumination->level(level).sample(x)) - sigma * R);
    const Channels phi = toChannels(star.luminosity);
    Channels flux{};
    // Paper 000 eq. 2, DESIGN.md: F_c = Φ_c/(4π r²) exp(−k_c τ_path / a), here without its 1/r².
    for (std::size_t c = 0; c < 3; ++c) flux[c] = phi[c] / (4.0 * std::numbers::pi) * std::exp(-k[c] * tauPath / a);
    const glm::dvec3 toStar = star.position - x;
    double theta0, dTheta, weight;
    const int n = march::starStepSubsamples(toStar, d, ds, R, theta0, dTheta, weight);
    Channels out{};
    if (n > 0) {
        // Near the star: the step's equiangular sub-samples, each with its own μ (as star_light.glsl).
        for (int j = 0; j < n; ++j) {
            double oneMinusMu;
            const double mu = march::starSubsampleMu(theta0 + (j + 0.5) * dTheta, oneMinusMu);
            for (std::size_t c = 0; c < 3; ++c) out[c] += tableValue(o, k, tableTau, mu, c);
        }
        for (std::size_t c = 0; c < 3; ++c) out[c] *= weight / l * flux[c];  // S per voxel length
        return out;
    }
    const double r2 = glm::dot(toStar, toStar);
    const double invR2 = march::starInverseSquare(r2, R);
    // μ: starlight's direction of travel (star → sample) against the direction from the sample
    // to the camera (DESIGN.md); +1 is forward scattering.
    const double mu = r2 > 0.0 ? glm::dot(toStar, d) / std::sqrt(r2) : 0.0;
    // S(τ_c, μ) per voxel length (DESIGN.md "Table normalization").
    for (std::size_t c = 0; c < 3; ++c) out[c] = tableValue(o, k, tableTau, mu, c) / l * flux[c] * invR2;
    return out;
}

LitGrid bakeLitVolume(const RenderScene& scene, int level, StarPass pass, const glm::dvec3& camera, double step) {
    const volumes::DustGrid& dust = scene.dust->level(level);
    const RenderOptics& o = scene.optics;
    const Channels k = toChannels(o.extinctionRatio);
    const double a = std::max(o.albedo, march::k_minAlbedo);
    const double l = dust.voxelLength(), R = march::k_voxelSphereRadius * l;
    const double beta = litSaturationSlope(*o.table);
    LitGrid g{volumes::Grid<glm::vec4>(dust.dims(), dust.box(), volumes::MemoryBudget::system(), "lit volume"),
              litScales(scene, level, pass, storedRatio(o, k, beta), beta, step),
              {beta * k[0] * l, beta * k[1] * l, beta * k[2] * l}};
    // The interstellar extinction in front of the nebula is in the GPU's star flux (u_starFlux),
    // hence in its bake: the same here.
    const Channels interstellar{std::exp(-k[0] * o.interstellarDepthV), std::exp(-k[1] * o.interstellarDepthV),
                                std::exp(-k[2] * o.interstellarDepthV)};
    // The first pass holds the multiple scattering too (bake.comp).
    const MultipleScattering* ms = pass.first == 0 ? scene.multipleScattering : nullptr;
    const volumes::GridDims& n = dust.dims();
    tbb::parallel_for(0, n.nz, [&](int kz) {
        for (int j = 0; j < n.ny; ++j)
            for (int i = 0; i < n.nx; ++i) {
                const double sigma = o.densityScale * double(dust.at(i, j, kz));
                const glm::dvec3 x = dust.voxelCenter(i, j, kz);
                const double len = glm::length(x - camera);
                const glm::dvec3 d = len > 0.0 ? (x - camera) / len : glm::dvec3(0.0, 0.0, -1.0);
                // T/τ at the voxel's τ_V, or its thin limit below half a row (bake.comp).
                const double tau = std::max(sigma * l, thinTau(o));
                Channels perDust{};
                for (int s = pass.first; s < pass.first + pass.count; ++s) {
                    const Channels c = starSource(scene, scene.stars[std::size_t(s)], level, x, d, 0.0, sigma, tau, R, l, k, a);
                    for (std::size_t ch = 0; ch < 3; ++ch) perDust[ch] += c[ch] * l / tau * interstellar[ch];
                }
                for (std::size_t ch = 0; ms && ch < 3; ++ch) {
                    // k_c m_c toward the camera, weighted as the lit march weighs it
                    // (march_shared.glsl's litMultipleFactor), dimmed as the stars' light.
                    const glm::vec4 m = ms->moments[ch].sample(x);
                    perDust[ch] += interstellar[ch] * k[ch] *
                                   march::multipleScatteringSource(double(m.w), glm::dvec3(m.x, m.y, m.z), -d, ms->g) *
                                   march::litMultipleFactor(k[ch] * sigma / a, R, step);
                }
                // The table's saturation taken out at the voxel's σ (march_shared.glsl).
                for (std::size_t ch = 0; ch < 3; ++ch) perDust[ch] /= march::litSaturation(1.0, g.saturation[ch] * sigma);
                glm::vec4 v;
                // In float, as the GPU stores it.
                for (int ch = 0; ch < 3; ++ch)
                    v[ch] = float(std::max(
                        std::log(std::max(perDust[std::size_t(ch)], 1e-300)) - double(g.scales.logScale),
                        march::k_litLogFloor));
                v[3] = float(sigma);
                g.values.at(i, j, kz) = v;
            }
    });
    return g;
}

// One march along a ray through level `level` (the reference of march.comp), for the stars of
// `pass` (and the emission when `emission`): their source exact per sample, or from the lit
// volume `lit` outside the exact zones. The steps shifted by `jitter` − 1/2 of a step (the pixel's
// rayJitter; 1/2: the samples at the midpoints from the box's entry).
RaySample marchPass(const RenderScene& scene, int level, const glm::dvec3& origin,
                    const glm::dvec3& direction, double maxDistance, const MarchSettings& settings,
                    StarPass pass, bool emission, const LitGrid* lit, double jitter = 0.5) {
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
        // The voxel sphere of equal volume (DESIGN.md): R = l (3/4π)^{1/3}, the table's voxel.
        const double R = march::k_voxelSphereRadius * l;
        const int steps = std::max(1, int(std::ceil((t1 - t0) / (settings.stepVoxels * l))));
        const double ds = (t1 - t0) / steps;
        // The start of the steps, shifted by the pixel's jitter (march.comp's tStart), the first
        // and last steps ending at the box (march_shared.glsl jitteredStepLength).
        const double shift = (jitter - 0.5) * ds;
        const double tStart = t0 + shift;
        // The lit volume's rays, unless this one meets an exact zone of the pass's stars: then
        // the exact term (march_shared.glsl, as march.comp's u_zoneSplit).
        bool exact = lit == nullptr;
        for (int s = pass.first; !exact && s < pass.first + pass.count; ++s)
            exact = march::rayMeetsBall(d, t0, t1, scene.stars[std::size_t(s)].position - origin, litStarZone(dust, settings));
        const double cameraZone = lit ? litCameraZone(dust, settings) : 0.0;
        for (int i = 0; i < steps; ++i) {
            const double t = tStart + (i + 0.5) * ds;
            const glm::dvec3 x = origin + d * t;
            const double len = march::jitteredStepLength(i, steps, ds, shift);  // this step's length
            // Samples closer to the camera than its zone: exact too (march.comp's nearEnd).
            const bool exactHere = exact || t < cameraZone;
            glm::vec4 litSample(0.0f);
            if (!exactHere) litSample = lit->values.sample(x);
            const double sigma = exactHere ? o.densityScale * double(dust.sample(x))  // V-band τ_sct per pc
                                       : double(litSample.a);
            Channels emitted{}, scattered{};
            if (emission && scene.emission) {
                const glm::vec3 e = scene.emission->sample(x);
                emitted = {o.emissionScale.r * double(e.x), o.emissionScale.g * double(e.y),
                           o.emissionScale.b * double(e.z)};
            }
            if (emission && scene.multipleScattering && sigma > 0.0 && exactHere) {
                // The light scattered more than once, a source like the emission's (in the
                // first pass, as the GPU): σ_sct,c = k_c σ times the moments' source toward the
                // camera (march_shared.glsl), at every exact sample, the zones' included (as
                // march.comp's exact program). Outside the exact zones the lit volume holds it.
                const MultipleScattering& ms = *scene.multipleScattering;
                for (std::size_t c = 0; c < 3; ++c) {
                    const glm::vec4 m = ms.moments[c].sample(x);
                    emitted[c] += k[c] * sigma *
                                  march::multipleScatteringSource(double(m.w), glm::dvec3(m.x, m.y, m.z), -d, ms.g);
                }
            }
            if (sigma > 0.0) {
                if (exactHere) {
                    for (int s = pass.first; s < pass.first + pass.count; ++s) {
                        const Channels c = starSource(scene, scene.stars[std::size_t(s)], level, x, d, len, sigma, sigma * l, R, l, k, a);
                        for (std::size_t ch = 0; ch < 3; ++ch) scattered[ch] += c[ch];
                    }
                } else {
                    // J = σ Ĵ (bake.comp), its interstellar factor divided out here: this march
                    // applies it with the transmittance in front.
                    for (std::size_t ch = 0; ch < 3; ++ch)
                        if (double(litSample[int(ch)]) > march::k_litLogFloor)  // the floor: no source
                            scattered[ch] = sigma * std::exp(double(litSample[int(ch)]) + double(lit->scales.logScale)) *
                                            march::litSaturation(1.0, lit->saturation[ch] * sigma) / entry[ch];
                }
            }
            // The table's S already includes the voxel's self-shielding on the way out, so the
            // scattered light is dimmed by the dust in front of the voxel sphere only: the
            // transmittance at t − R, the last R taken at the sample's density (exact for uniform
            // dust), never more than at the box's entry (march_shared.glsl sampleFrontSpan).
            // Emission is a plain emissivity.
            const double frontSpan = march::sampleFrontSpan(i, ds, shift, R);
            for (std::size_t c = 0; c < 3; ++c) {
                const double kappa = k[c] * sigma / a;  // extinction per pc, τ_opt = τ_sct/a
                const double attenuation = std::exp(-kappa * len);
                // A transmittance that has underflowed to 0 stays 0 (not 0 · Inf for τ ≳ 1e3 per voxel).
                const double front = transmittance[c] > 0.0
                    ? std::min(transmittance[c] * std::exp(kappa * frontSpan), entry[c]) : 0.0;
                // Emission constant over the step, integrated exactly: ∫ e^{-κs} ds.
                const double weight = march::emissionStepWeight(kappa, len);
                radiance[c] += front * scattered[c] * len + transmittance[c] * emitted[c] * weight;
                transmittance[c] *= attenuation;
            }
            depth += sigma * len;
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

}  // namespace

RaySample marchRayCpu(const RenderScene& scene, int level, const glm::dvec3& origin,
                      const glm::dvec3& direction, double maxDistance,
                      const MarchSettings& settings) {
    return marchPass(scene, level, origin, direction, maxDistance, settings,
                     {0, int(scene.stars.size())}, true, nullptr);
}

namespace {

image::Image renderLevel(const RenderScene& scene, const View& view, int level,
                         const MarchSettings& settings, image::Image* transmittance) {
    image::Image img(view.width, view.height, {"R", "G", "B"});
    if (transmittance) *transmittance = image::Image(view.width, view.height, {"R", "G", "B"});
    // The passes of the GPU (GpuRenderer::k_starsPerPass stars each), each with its lit volume
    // for this camera position unless the exact source is asked for; a pass with no stars (the
    // emission alone) is exact. Without the lit volume one march serves every star at once.
    std::vector<StarPass> passes;
    std::vector<std::optional<LitGrid>> lits;
    if (settings.exactSource || scene.stars.empty() || level > 0) {  // as GpuRenderer::render
        passes.push_back({0, int(scene.stars.size())});
        lits.emplace_back();
    } else {
        for (int first = 0; first < int(scene.stars.size()); first += GpuRenderer::k_starsPerPass) {
            passes.push_back({first, std::min(GpuRenderer::k_starsPerPass, int(scene.stars.size()) - first)});
            lits.emplace_back(bakeLitVolume(scene, level, passes.back(), view.camera.position,
                                            settings.stepVoxels * scene.dust->level(level).voxelLength()));
        }
    }
    const image::PixelRect r = view.region;
    tbb::parallel_for(r.y0, r.y1, [&](int y) {
        for (int x = r.x0; x < r.x1; ++x) {
            const double u = 2.0 * (x + 0.5) / view.width - 1.0;
            const double v = 2.0 * (y + 0.5) / view.height - 1.0;
            if (!view.hasRay(u, v)) continue;  // outside a fisheye: black, nothing seen through
            optics::Rgb radiance{0.0, 0.0, 0.0};
            RaySample first;
            const double jitter =
                jittersLevel(settings, level) ? march::rayJitter(std::uint32_t(x), std::uint32_t(y)) : 0.5;
            for (std::size_t p = 0; p < passes.size(); ++p) {
                const RaySample s = marchPass(scene, level, view.camera.position, view.direction(u, v),
                                              std::numeric_limits<double>::infinity(), settings,
                                              passes[p], p == 0, lits[p] ? &*lits[p] : nullptr, jitter);
                radiance = {radiance.r + s.radiance.r, radiance.g + s.radiance.g, radiance.b + s.radiance.b};
                if (p == 0) first = s;  // the transmittance of the first pass (as the GPU)
            }
            img.at(x, y, 0) = float(radiance.r);
            img.at(x, y, 1) = float(radiance.g);
            img.at(x, y, 2) = float(radiance.b);
            if (transmittance) {
                transmittance->at(x, y, 0) = float(first.transmittance.r);
                transmittance->at(x, y, 1) = float(first.transmittance.g);
                transmittance->at(x, y, 2) = float(first.transmittance.b);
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
    // Texel centres at ((i + 0.5)/W, (j + 0.5)/H), as a GL_LINEAR texture with REPEAT in u
    // (march_shared.glsl backgroundCoordinate, background.comp's).
    const glm::dvec2 uv = march::backgroundCoordinate(glm::normalize(direction));
    const double x = uv.x * bg.width - 0.5, y = std::clamp(uv.y * bg.height - 0.5, 0.0, double(bg.height - 1));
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
            const double k = scene.backgroundGain;
            img.at(x, y, 0) += float(k * b.r * double(transmittance.at(x, y, 0)));
            img.at(x, y, 1) += float(k * b.g * double(transmittance.at(x, y, 1)));
            img.at(x, y, 2) += float(k * b.b * double(transmittance.at(x, y, 2)));
        }
    });
}

}  // namespace dustdome::render
