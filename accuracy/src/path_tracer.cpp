#include "dustdome/accuracy/path_tracer.h"

#include "dustdome/base/error.h"
#include "dustdome/base/format.h"
#include "dustdome/render/cpu_renderer.h"
#include "medium_scales.h"
#include "transport.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <utility>
#include <vector>

namespace dustdome::accuracy {

void ReferenceSettings::validate() const {
    if (samplesPerPixel < 1)
        throw Error("reference: samplesPerPixel must be >= 1 (got " + std::to_string(samplesPerPixel) + ")");
    if (maxScatterings < 1)
        throw Error("reference: maxScatterings must be >= 1 (got " + std::to_string(maxScatterings) + ")");
}

namespace {

// The albedo below which dust is black and opaque, as in the fast renderer (cpu_renderer.cpp):
// τ_opt = τ_sct / a would divide by zero at a = 0.
constexpr double k_minAlbedo = 1e-6;

// The floor of the delta-tracking majorant, in tentative collisions per crossing of the scene's
// bounds: where there is little or no dust the tentative collisions still estimate emission (j/σ̄,
// tracePath), so they must not thin out to nothing.
constexpr double k_tentativePerCrossing = 16.0;

// Samples per star and path segment for the direct light (tracePath), each set stratified:
// uniform along the segment, and equiangular about the star. Chosen by measurement
// (docs/accuracy.md "Variance near a star").
constexpr int k_uniformSamples = 8;
constexpr int k_equiangularSamples = 2;


// One channel of the scene as a Medium (transport.h): σ_ext(x) = s_c · dust(x), with
// s_c = densityScale · k_c / a (DESIGN.md "Channels", "Albedo and depths"), over the union of the
// dust and emission boxes.
struct SceneChannel {
    const render::RenderScene* scene;
    const volumes::DustGrid* dust;
    volumes::Box bounds;
    double scale = 0.0;        // s_c
    double sigmaMajorant = 0.0;
    double emissionScale = 0.0;  // emissionScale_c
    int channel = 0;
    double albedo = 1.0;
    double extent = 1.0;  // the bounds' longest edge

    bool clip(const glm::dvec3& o, const glm::dvec3& d, double& t0, double& t1) const {
        return bounds.clipRay(o, d, t0, t1);
    }
    double majorant() const { return sigmaMajorant; }
    double sigmaExt(const glm::dvec3& x) const { return scale * double(dust->sample(x)); }
    double emission(const glm::dvec3& x) const {
        if (!scene->emission) return 0.0;
        const glm::vec3 e = scene->emission->sample(x);
        return emissionScale * double(e[channel]);
    }
};

struct Prepared {
    std::array<SceneChannel, 3> channels;
    std::array<double, 3> interstellar{};  // exp(−k_c τ_ISM)
};

using detail::channelOf;

Prepared prepare(const render::RenderScene& scene) {
    scene.validate();
    const volumes::DustGrid& dust = scene.dust->level(0);
    volumes::Box bounds = dust.box();
    if (scene.emission) {
        const glm::dvec3 lo = glm::min(bounds.origin, scene.emission->box().origin);
        const glm::dvec3 hi = glm::max(bounds.max(), scene.emission->box().max());
        bounds = {lo, hi - lo};
    }
    const detail::MediumScales m = detail::mediumScales(scene, bounds);
    Prepared p;
    for (int c = 0; c < 3; ++c) {
        const std::size_t i = std::size_t(c);
        SceneChannel& ch = p.channels[i];
        ch.scene = &scene;
        ch.dust = &dust;
        ch.bounds = bounds;
        ch.channel = c;
        ch.extent = m.extent;
        ch.albedo = m.albedo;
        ch.scale = m.scale[i];
        ch.emissionScale = channelOf(scene.optics.emissionScale, c);
        ch.sigmaMajorant = m.majorant[i];
        p.interstellar[i] = m.interstellar[i];
    }
    return p;
}

}  // namespace

namespace detail {

MediumScales mediumScales(const render::RenderScene& scene, const volumes::Box& bounds) {
    const volumes::DustGrid& dust = scene.dust->level(0);
    float peak = 0.0f;
    for (std::size_t i = 0; i < dust.values().size(); ++i) {
        const float v = dust.values()[i];
        if (!std::isfinite(v) || v < 0.0f)
            throw Error("reference: dust voxel " + std::to_string(i) + " is " + shortNumber(double(v)) +
                        "; depths must be finite and >= 0");
        peak = std::max(peak, v);
    }
    const render::RenderOptics& o = scene.optics;
    if (!(o.densityScale >= 0.0) || !std::isfinite(o.densityScale))
        throw Error("reference: densityScale must be finite and >= 0 (got " + shortNumber(o.densityScale) + ")");
    const double a = std::max(o.albedo, k_minAlbedo);
    MediumScales m;
    m.albedo = std::min(1.0, a);
    m.extent = std::max({bounds.size.x, bounds.size.y, bounds.size.z});
    for (int c = 0; c < 3; ++c) {
        const std::size_t i = std::size_t(c);
        m.scale[i] = o.densityScale * channelOf(o.extinctionRatio, c) / a;
        // Trilinear samples never exceed the largest voxel (float rounding: a relative 1e-6 more).
        // Where there is no dust the tentative collisions still estimate emission (j/σ̄), so σ̄
        // has a floor of k_tentativePerCrossing per crossing of the bounds.
        m.majorant[i] = std::max(m.scale[i] * double(peak) * (1.0 + 1e-6), k_tentativePerCrossing / m.extent);
        m.interstellar[i] = std::exp(-channelOf(o.extinctionRatio, c) * o.interstellarDepthV);
    }
    return m;
}

}  // namespace detail

namespace {

struct PathCounters {
    std::uint64_t collisions = 0, capped = 0;
};

// One backward path for one channel: the radiance arriving at `origin` from `direction`.
double tracePath(const SceneChannel& m, const optics::PhaseFunction& phase, glm::dvec3 x, glm::dvec3 d,
                 int maxScatterings, detail::Rng& rng, PathCounters& counters) {
    const render::RenderScene& scene = *m.scene;
    double L = 0.0, throughput = 1.0;
    auto background = [&](const glm::dvec3& dir) {
        if (!scene.background) return 0.0;
        return channelOf(render::sampleBackground(*scene.background, dir), m.channel);
    };
    const double invMajorant = 1.0 / m.majorant();
    // The direct light from the stars scattered once along the path's straight line from x0 in
    // direction dir through the medium, [s0, s1): ∫ T(x0, s) σ_sct(s) p(μ)/(2π) Φ_c/(4π r²) T_star ds
    // (paper 000 eq. 1-2 with the exact transmittances, by ratio tracking on the camera's side
    // and on the star's). Two samplings of s per star, combined by multiple importance sampling
    // with the balance heuristic over their sample densities (Veach & Guibas 1995, "Optimally
    // combining sampling techniques for Monte Carlo rendering", eq. 8; for a point light in a
    // medium, Kulla & Fajardo 2012, "Importance sampling techniques for path tracing in
    // participating media", section 4): k_uniformSamples stratified uniform ones (density
    // n_u/(s1 − s0)), which find the dust wherever it lies along the line, and
    // k_equiangularSamples stratified equiangular ones (Kulla & Fajardo eq. 4-6: s = Δ + b tan θ,
    // θ uniform between the ends' angles, density n_e b/((θ1 − θ0) r²)), whose density cancels
    // the star's 1/r². Next-event estimation from points weighs each by 1/r², whose variance
    // diverges near a point star in 3D (∫ r⁻⁴ r² dr); with the equiangular samples in the mix a
    // line that passes at b from the star scores at most its equiangular bound (θ1 − θ0)/b.
    auto direct = [&](const glm::dvec3& x0, const glm::dvec3& dir, double s0, double s1) {
        double sum = 0.0;
        if (!(s1 > s0)) return sum;
        const double uniformDensity = k_uniformSamples / (s1 - s0);
        for (const render::RenderStar& star : scene.stars) {
            const glm::dvec3 v = star.position - x0;
            const double delta = glm::dot(v, dir);
            const double b = glm::length(v - delta * dir);
            // A line through the star itself (b = 0) has probability zero: uniform samples only.
            const bool equiangular = b > 0.0;
            const double th0 = equiangular ? std::atan((s0 - delta) / b) : 0.0;
            const double th1 = equiangular ? std::atan((s1 - delta) / b) : 0.0;
            const double lum = channelOf(star.luminosity, m.channel);
            auto score = [&](double s) {
                const glm::dvec3 p = x0 + s * dir;
                const double sigma = m.sigmaExt(p);
                if (!(sigma > 0.0)) return 0.0;
                const glm::dvec3 toStar = star.position - p;
                const double r2 = glm::dot(toStar, toStar);
                if (!(r2 > 0.0)) return 0.0;
                const double r = std::sqrt(r2);
                const glm::dvec3 w = toStar / r;
                const double density =
                    uniformDensity + (equiangular ? k_equiangularSamples * b / ((th1 - th0) * r2) : 0.0);
                const double Tcam = detail::ratioTrack(m, x0, dir, s0, s, rng);
                if (!(Tcam > 0.0)) return 0.0;
                double c0, c1, T = 1.0;
                if (m.clip(p, w, c0, c1) && c0 < r) T = detail::ratioTrack(m, p, w, c0, std::min(c1, r), rng);
                if (!(T > 0.0)) return 0.0;
                // μ: starlight's direction of travel (−w) against the direction back along the
                // path (−dir), DESIGN.md; +1 is forward scattering.
                const double mu = glm::dot(w, dir);
                return Tcam * m.albedo * sigma * phase.pdf(mu) / (2.0 * std::numbers::pi) * lum /
                       (4.0 * std::numbers::pi * r2) * T / density;
            };
            for (int k = 0; k < k_uniformSamples; ++k)
                sum += score(s0 + (k + rng.uniform()) / k_uniformSamples * (s1 - s0));
            if (equiangular)
                for (int k = 0; k < k_equiangularSamples; ++k) {
                    const double th = th0 + (k + rng.uniform()) / k_equiangularSamples * (th1 - th0);
                    sum += score(std::clamp(delta + b * std::tan(th), s0, s1));
                }
        }
        return sum;
    };
    for (int scatterings = 0;; ++scatterings) {
        double t0, t1;
        if (!m.clip(x, d, t0, t1)) return L + throughput * background(d);
        // The direct light along the whole line (its own transmittance), then the real collision
        // that carries the indirect light.
        if (!scene.stars.empty()) L += throughput * direct(x, d, t0, t1);
        const double t = detail::deltaTrack(m, x, d, t0, t1, rng, [&](const glm::dvec3& p) {
            // Null-collision emission estimator j/σ̄ (Novák et al. 2018 eq. 16).
            if (scene.emission) L += throughput * m.emission(p) * invMajorant;
        });
        if (!std::isfinite(t)) return L + throughput * background(d);
        ++counters.collisions;
        x += t * d;
        throughput *= m.albedo;  // σ_sct/σ_ext at a real collision
        if (scatterings + 1 >= maxScatterings) {
            ++counters.capped;
            return L;
        }
        if (!detail::roulette(throughput, rng)) return L;
        d = detail::rotateDirection(d, phase.sampleMu(rng.uniform()), rng.uniform());
    }
}

}  // namespace

ReferenceImage renderReference(const render::RenderScene& scene, const optics::PhaseFunction& phase,
                               const render::View& view, const ReferenceSettings& settings) {
    settings.validate();
    const Prepared p = prepare(scene);
    const auto start = std::chrono::steady_clock::now();
    ReferenceImage out;
    out.radiance = image::Image(view.width, view.height, {"R", "G", "B"});
    out.standardError = image::Image(view.width, view.height, {"R", "G", "B"});
    std::atomic<std::uint64_t> collisions{0}, capped{0};
    const image::PixelRect r = view.region;
    tbb::parallel_for(r.y0, r.y1, [&](int y) {
        PathCounters counters;
        for (int x = r.x0; x < r.x1; ++x) {
            // The pixel's centre, as renderCpu samples it: the comparison measures the model, not
            // the pixel filter. With pixelArea, a uniform position in the pixel per path.
            auto direction = [&](double px, double py) {
                return view.direction(2.0 * (x + px) / view.width - 1.0, 2.0 * (y + py) / view.height - 1.0);
            };
            const glm::dvec3 centre = direction(0.5, 0.5);
            const std::uint64_t pixel = std::uint64_t(y) * std::uint64_t(view.width) + std::uint64_t(x);
            for (int c = 0; c < 3; ++c) {
                detail::Rng rng(settings.seed, pixel * 3 + std::uint64_t(c));
                double sum = 0.0, sum2 = 0.0;
                for (int s = 0; s < settings.samplesPerPixel; ++s) {
                    const double px = settings.pixelArea ? rng.uniform() : 0.5;
                    const double py = settings.pixelArea ? rng.uniform() : 0.5;
                    const glm::dvec3 dir = settings.pixelArea ? direction(px, py) : centre;
                    const double L = tracePath(p.channels[std::size_t(c)], phase, view.camera.position, dir,
                                               settings.maxScatterings, rng, counters);
                    sum += L;
                    sum2 += L * L;
                }
                const double n = settings.samplesPerPixel;
                const double mean = sum / n;
                const double var = n > 1 ? std::max(0.0, (sum2 - n * mean * mean) / (n - 1.0)) : 0.0;
                const double k = p.interstellar[std::size_t(c)];
                out.radiance.at(x, y, std::size_t(c)) = float(k * mean);
                out.standardError.at(x, y, std::size_t(c)) = float(k * std::sqrt(var / n));
            }
        }
        collisions += counters.collisions;
        capped += counters.capped;
    });
    out.stats.paths = std::uint64_t(r.x1 - r.x0) * std::uint64_t(r.y1 - r.y0) * 3 * std::uint64_t(settings.samplesPerPixel);
    out.stats.realCollisions = collisions;
    out.stats.cappedPaths = capped;
    out.stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return out;
}

double relativeNoise(const ReferenceImage& image, const image::PixelRect& r) {
    std::vector<std::pair<double, double>> pixels;  // |L|, |standard error|
    for (int y = r.y0; y < r.y1; ++y)
        for (int x = r.x0; x < r.x1; ++x) {
            double l2 = 0, e2 = 0;
            for (std::size_t c = 0; c < 3; ++c) {
                const double l = image.radiance.at(x, y, c), e = image.standardError.at(x, y, c);
                l2 += l * l;
                e2 += e * e;
            }
            pixels.emplace_back(std::sqrt(l2), std::sqrt(e2));
        }
    if (pixels.empty()) return 0.0;
    auto quantile = [](std::vector<double>& v, double q) {
        const std::size_t k = std::min(v.size() - 1, std::size_t(q * double(v.size())));
        std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(k), v.end());
        return v[k];
    };
    std::vector<double> level;
    for (const auto& [l, e] : pixels) level.push_back(l);
    const double lit = k_noiseLitFraction * quantile(level, 0.99);
    std::vector<double> relative;
    for (const auto& [l, e] : pixels)
        if (l > 0 && l >= lit) relative.push_back(e / l);
    return relative.empty() ? 0.0 : quantile(relative, 0.9);
}

ProgressiveReference renderReferenceToNoise(const render::RenderScene& scene, const optics::PhaseFunction& phase,
                                            const render::View& view, const ReferenceSettings& settings,
                                            const NoiseTarget& target, const std::function<void(int, double)>& onPass) {
    if (!(target.relative > 0) || target.firstSamples < 1 || target.maxSamples < target.firstSamples)
        throw Error("reference: the noise target needs relative > 0 and 1 <= firstSamples <= maxSamples");
    // Passes with one seed would draw the same paths, which pooling takes for independent.
    if (target.seedStride < 1) throw Error("reference: the noise target's seedStride must be >= 1");
    ProgressiveReference out;
    const image::PixelRect r = view.region;
    int next = target.firstSamples;
    for (std::uint64_t pass = 0;; ++pass) {
        ReferenceSettings s = settings;
        s.samplesPerPixel = next;
        s.seed = settings.seed + pass * target.seedStride;
        ReferenceImage part = renderReference(scene, phase, view, s);
        if (pass == 0) {
            out.image = std::move(part);
        } else {
            // Pooled: mean (n1 m1 + n2 m2)/(n1 + n2); the standard error of that mean,
            // √(n1² e1² + n2² e2²)/(n1 + n2), independent passes.
            const double n1 = out.samplesPerPixel, n2 = next, n = n1 + n2;
            for (int y = r.y0; y < r.y1; ++y)
                for (int x = r.x0; x < r.x1; ++x)
                    for (std::size_t c = 0; c < 3; ++c) {
                        float& m = out.image.radiance.at(x, y, c);
                        float& e = out.image.standardError.at(x, y, c);
                        const double m1 = m, e1 = e;
                        const double m2 = part.radiance.at(x, y, c), e2 = part.standardError.at(x, y, c);
                        m = float((n1 * m1 + n2 * m2) / n);
                        e = float(std::sqrt(n1 * n1 * e1 * e1 + n2 * n2 * e2 * e2) / n);
                    }
            out.image.stats.paths += part.stats.paths;
            out.image.stats.realCollisions += part.stats.realCollisions;
            out.image.stats.cappedPaths += part.stats.cappedPaths;
            out.image.stats.seconds += part.stats.seconds;
        }
        out.samplesPerPixel += next;
        out.noise = target.measure ? target.measure(out.image) : relativeNoise(out.image, r);
        out.met = out.noise <= target.relative;
        if (onPass) onPass(out.samplesPerPixel, out.noise);
        if (out.met || out.samplesPerPixel >= target.maxSamples) return out;
        // Noise ∝ 1/√n (the standard error of a mean): the paths that are missing, with 10% to
        // spare, between 1× and 3× those so far.
        const double wanted = out.samplesPerPixel * (out.noise / target.relative) * (out.noise / target.relative) * 1.1;
        if (target.stopWhenOutOfReach && wanted > target.maxSamples) {
            out.outOfReach = true;
            return out;
        }
        const double more = std::clamp(wanted - out.samplesPerPixel, double(out.samplesPerPixel), 3.0 * out.samplesPerPixel);
        next = int(std::min(more, double(target.maxSamples - out.samplesPerPixel)));
    }
}

ReferenceRay traceReferenceRay(const render::RenderScene& scene, const optics::PhaseFunction& phase,
                               const glm::dvec3& origin, const glm::dvec3& direction, int paths,
                               std::uint64_t seed, std::uint64_t stream) {
    if (paths < 1) throw Error("reference: paths must be >= 1 (got " + std::to_string(paths) + ")");
    const Prepared p = prepare(scene);
    const glm::dvec3 d = glm::normalize(direction);
    double mean[3], se[3];
    PathCounters counters;
    for (int c = 0; c < 3; ++c) {
        detail::Rng rng(seed, stream * 3 + std::uint64_t(c));
        double sum = 0.0, sum2 = 0.0;
        for (int s = 0; s < paths; ++s) {
            const double L = tracePath(p.channels[std::size_t(c)], phase, origin, d, 100000, rng, counters);
            sum += L;
            sum2 += L * L;
        }
        const double n = paths, m = sum / n;
        const double var = n > 1 ? std::max(0.0, (sum2 - n * m * m) / (n - 1.0)) : 0.0;
        mean[c] = p.interstellar[std::size_t(c)] * m;
        se[c] = p.interstellar[std::size_t(c)] * std::sqrt(var / n);
    }
    return {{mean[0], mean[1], mean[2]}, {se[0], se[1], se[2]}};
}

}  // namespace dustdome::accuracy
