#include "dustdome/accuracy/sphere.h"

#include "dustdome/base/error.h"
#include "dustdome/base/format.h"
#include "dustdome/optics/extinction.h"
#include "dustdome/render/auto_quality.h"
#include "dustdome/render/cpu_renderer.h"
#include "dustdome/render/gpu_renderer.h"
#include "dustdome/render/multiple_scattering.h"
#include "dustdome/render/scene_preparer.h"
#include "dustdome/volumes/illumination.h"
#include "dustdome/volumes/pyramid.h"
#include "transport.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <memory>
#include <optional>
#include <cmath>
#include <numbers>
#include <vector>

namespace dustdome::accuracy {

void SphereProblem::validate() const {
    if (!(opticalDepth > 0.0) || !std::isfinite(opticalDepth))
        throw Error("sphere: opticalDepth must be finite and > 0 (got " + shortNumber(opticalDepth) + ")");
    if (!(albedo >= 0.0 && albedo <= 1.0))
        throw Error("sphere: albedo must be in [0, 1] (got " + shortNumber(albedo) + ")");
    if (!phase) throw Error("sphere: no phase function");
}

namespace {

// The unit sphere in units of its radius, σ_ext = τ; delta tracking against 1.5 τ so that null
// collisions are exercised too (as the slab).
struct SphereMedium {
    double tau;
    bool clip(const glm::dvec3& o, const glm::dvec3& d, double& t0, double& t1) const {
        // |o + t d| = 1 from inside: t = −b + √(b² − c), b = o·d, c = |o|² − 1 ≤ 0.
        const double b = glm::dot(o, d), c = glm::dot(o, o) - 1.0;
        t0 = 0.0;
        t1 = -b + std::sqrt(std::max(0.0, b * b - c));
        return t1 > 0.0;
    }
    double majorant() const { return 1.5 * tau; }
    double sigmaExt(const glm::dvec3&) const { return tau; }
};

struct Tally {
    double s = 0, s2 = 0, direct = 0, once = 0, once2 = 0;
};

}  // namespace

SphereResult simulateSphere(const SphereProblem& p, std::uint64_t photons, std::uint64_t seed) {
    p.validate();
    constexpr std::uint64_t k_block = 4096;
    const std::uint64_t blocks = std::max<std::uint64_t>(1, (photons + k_block - 1) / k_block);
    const SphereMedium medium{p.opticalDepth};
    std::vector<Tally> tallies(blocks);
    tbb::parallel_for(std::uint64_t(0), blocks, [&](std::uint64_t block) {
        detail::Rng rng(seed, block);
        Tally t;
        for (std::uint64_t n = 0; n < k_block; ++n) {
            // From the centre, isotropic (the star).
            glm::dvec3 x{0.0};
            glm::dvec3 d = detail::rotateDirection({0.0, 0.0, 1.0}, 2.0 * rng.uniform() - 1.0, rng.uniform());
            double w = 1.0;
            int collisions = 0;
            for (;;) {
                double t0, t1;
                medium.clip(x, d, t0, t1);
                const double s = detail::deltaTrack(medium, x, d, t0, t1, rng, [](const glm::dvec3&) {});
                if (!std::isfinite(s)) break;  // leaves the sphere
                x += s * d;
                w *= p.albedo;  // σ_sct/σ_ext at a real collision (DESIGN.md: weight × a)
                ++collisions;
                if (!detail::roulette(w, rng)) {
                    w = 0.0;
                    break;
                }
                d = detail::rotateDirection(d, p.phase->sampleMu(rng.uniform()), rng.uniform());
            }
            if (w > 0.0) {
                if (collisions > 0) {
                    t.s += w;
                    t.s2 += w * w;
                    if (collisions == 1) t.once += w, t.once2 += w * w;
                } else {
                    t.direct += w;
                }
            }
        }
        tallies[block] = t;
    });
    Tally sum;  // in block order: deterministic
    for (const Tally& t : tallies)
        sum.s += t.s, sum.s2 += t.s2, sum.direct += t.direct, sum.once += t.once, sum.once2 += t.once2;
    const double n = double(blocks * k_block);
    SphereResult out;
    out.photons = blocks * k_block;
    out.escapedScattered = sum.s / n;
    auto se = [n](double s, double s2) { return std::sqrt(std::max(0.0, s2 / n - (s / n) * (s / n)) / (n - 1.0)); };
    out.escapedScatteredError = se(sum.s, sum.s2);
    out.escapedOnce = sum.once / n;
    out.escapedOnceError = se(sum.once, sum.once2);
    out.escapedDirect = sum.direct / n;
    out.absorbed = 1.0 - out.escapedScattered - out.escapedDirect;
    return out;
}

std::unique_ptr<volumes::DustPyramid> uniformSpherePyramid(int n, double radius, double sigma, bool half) {
    const volumes::MemoryBudget budget = volumes::MemoryBudget::system();
    const volumes::Box box{{-1, -1, -1}, {2, 2, 2}};
    volumes::DustGrid grid({n, n, n}, box, budget, half ? "uniform half sphere" : "uniform sphere");
    const glm::dvec3 v = grid.voxelSize();
    tbb::parallel_for(0, n, [&](int k) {
        for (int j = 0; j < n; ++j)
            for (int i = 0; i < n; ++i) {
                int inside = 0;
                for (int s = 0; s < 64; ++s) {
                    const glm::dvec3 x = box.origin + (glm::dvec3(i, j, k) + (glm::dvec3(s % 4, (s / 4) % 4, s / 16) + 0.5) / 4.0) * v;
                    inside += glm::length(x) < radius && (!half || x.x >= 0.0);
                }
                grid.at(i, j, k) = float(sigma * inside / 64.0);
            }
    });
    return std::make_unique<volumes::DustPyramid>(std::move(grid), 4, budget);
}

optics::ScatteringTableParams sphereTableParams(double albedo, double g, std::uint64_t photons, std::uint64_t seed) {
    optics::ScatteringTableParams p;
    p.albedo = albedo;
    p.phase = std::make_shared<optics::HenyeyGreenstein>(g);
    // The scene preparer's μ grid for these optics (AnimatedScatteringTables::tableAt).
    p.grid = optics::forwardPeakGrid({.tauCount = 101, .tauMin = 0.0, .tauMax = 1.0, .muBins = 72}, *p.phase);
    p.photons = photons;
    p.seed = seed;
    return p;
}

SphereRenderResult renderSphereEscape(const SphereRenderCase& c, const optics::ScatteringTable& table,
                                      render::GpuRenderer* gpu) {
    const volumes::MemoryBudget budget = volumes::MemoryBudget::system();
    // V-band τ_sct per pc: τ_ext = τ_sct / a along the radius.
    const auto pyramid = uniformSpherePyramid(c.grid, c.radius, c.albedo * c.opticalDepth / c.radius);
    const volumes::StarIllumination depths(*pyramid, {0, 0, 0}, budget);
    render::RenderScene scene;
    scene.dust = pyramid.get();
    scene.stars.push_back({{0, 0, 0}, {1, 1, 1}, &depths});
    scene.optics.albedo = c.albedo;
    scene.optics.extinctionRatio = optics::channelExtinctionRatios(3.1);
    scene.optics.table = &table;
    SphereRenderResult out;
    std::optional<render::MultipleScattering> ms;
    if (c.method == scene::MultipleScattering::Object && !c.singleOnly) {
        const optics::HenyeyGreenstein phase(c.g);
        render::MultipleScatteringStats st;
        render::MultipleScatteringParams mp = render::multipleScatteringParams(c.preset);
        if (c.photons) mp.photons = c.photons;
        if (c.maxGridEdge) mp.maxGridEdge = c.maxGridEdge;
        ms.emplace(render::computeMultipleScattering(scene, phase, mp, &st));
        out.multipleSeconds = st.seconds;
        scene.multipleScattering = &*ms;
    }
    // From 40 pc on +z, a square view that just frames the box.
    const double D = 40.0;
    const render::RenderCamera camera{{0, 0, D}, glm::dmat3(1.0)};
    const double fov = 2.0 * std::atan(1.0 / (D - 1.0)) * 180.0 / std::numbers::pi;
    const render::View view = render::perspectiveView(camera, fov, c.image, c.image);
    render::MarchSettings settings = render::frameMarchSettings(c.preset, scene, camera.position);
    settings.drawStars = false;  // the star's direct light is not scattered light
    if (c.singleOnly) settings.multiresLevels = 0;
    out.multiresLevels = settings.multiresLevels;
    const auto start = std::chrono::steady_clock::now();
    const image::Image img = gpu ? gpu->render(scene, view, settings) : render::renderCpu(scene, view, settings);
    out.renderSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    // F = Σ I Ω_pixel; the escaping fraction 4π D² F / L with L = 1 per channel (spherical
    // symmetry: the flux through the sphere of radius D is uniform over it).
    for (int y = 0; y < img.height; ++y)
        for (int x = 0; x < img.width; ++x) {
            const double omega = view.pixelSolidAngle(x, y);
            for (std::size_t ch = 0; ch < 3; ++ch) out.escaped[ch] += double(img.at(x, y, ch)) * omega;
        }
    for (double& e : out.escaped) e *= 4.0 * std::numbers::pi * D * D;
    return out;
}

MultipleScatteringTiming timeMultipleScattering(int grid, int stars, scene::QualityPreset preset, int runs) {
    // The uniform sphere at τ = 1 (a = 0.6), the stars at the centre and on a ring of 0.4 pc.
    const auto pyramid = uniformSpherePyramid(grid, 0.9, 0.6 / 0.9);
    render::RenderScene scene;
    scene.dust = pyramid.get();
    scene.optics.albedo = 0.6;
    scene.optics.extinctionRatio = optics::channelExtinctionRatios(3.1);
    for (int s = 0; s < stars; ++s) {
        const double phi = 2.0 * std::numbers::pi * s / std::max(1, stars - 1);
        const glm::dvec3 p = s == 0 ? glm::dvec3(0.0) : 0.4 * glm::dvec3(std::cos(phi), 0.3 * std::sin(2 * phi), std::sin(phi));
        scene.stars.push_back({p, {1.0 + 0.1 * s, 1.0, 1.0 - 0.1 * s}, nullptr});
    }
    const optics::HenyeyGreenstein phase(0.6);
    const render::MultipleScatteringParams params = render::multipleScatteringParams(preset);
    std::vector<double> seconds;
    MultipleScatteringTiming out;
    for (int r = 0; r < std::max(1, runs); ++r) {
        render::MultipleScatteringStats st;
        render::computeMultipleScattering(scene, phase, params, &st);
        seconds.push_back(st.seconds);
        out.photons = st.photons;
        out.cellSteps = st.cellSteps;
    }
    std::sort(seconds.begin(), seconds.end());
    out.medianSeconds = seconds[seconds.size() / 2];
    out.gridEdge = 0;
    for (int i = 0; i < pyramid->levelCount(); ++i)
        if (pyramid->level(i).dims().nx <= params.maxGridEdge) {
            out.gridEdge = pyramid->level(i).dims().nx;
            break;
        }
    return out;
}

}  // namespace dustdome::accuracy
