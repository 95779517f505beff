// The report's scenes and configurations, and one run that measures every configuration on every
// scene against the reference (docs/accuracy.md "Scenes and method").
#include "dustdome/accuracy/report.h"

#include "dustdome/base/format.h"
#include "dustdome/color/config.h"
#include "dustdome/optics/extinction.h"
#include "dustdome/render/auto_quality.h"
#include "dustdome/render/cpu_renderer.h"
#include "dustdome/render/scene_preparer.h"
#include "dustdome/volumes/generator.h"

#include <glm/geometric.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>

namespace dustdome::accuracy {

AccuracySizes AccuracySizes::quick() {
    // The full run's scenes, table and so fast images, bit for bit, against a reference of 64
    // paths per pixel instead of 256 (twice the noise): the CI gate checks the very images
    // docs/accuracy.md measures, in about 30 s on 2 quiet cores instead of a few minutes.
    AccuracySizes s;
    s.samplesPerPixel = 64;
    return s;
}

AccuracySizes AccuracySizes::small() {
    AccuracySizes s;
    s.gridResolution = 16;
    s.imageSize = 24;
    s.samplesPerPixel = 16;
    s.tablePhotons = 10000;
    s.tableTauRows = 200;
    return s;
}

std::string AccuracySizes::describe() const {
    return std::to_string(gridResolution) + "³ voxels, " + std::to_string(imageSize) +
           "² pixels, " + std::to_string(samplesPerPixel) +
           " reference paths per pixel and channel, a table of " + std::to_string(tableTauRows) +
           " τ rows × " + std::to_string(tablePhotons) + " photons";
}

std::string AccuracySceneSpec::name() const {
    char tau[32];
    std::snprintf(tau, sizeof tau, "%g", tauAcross);
    return std::string("tau ") + tau + (clumpy ? " clumpy" : " smooth") +
           (inside ? " inside" : " outside");
}

std::vector<AccuracySceneSpec> accuracyScenes() {
    std::vector<AccuracySceneSpec> specs;
    for (double tau : {0.1, 1.0, 10.0})
        for (bool clumpy : {false, true})
            for (bool inside : {false, true}) specs.push_back({tau, clumpy, inside});
    return specs;
}

std::unique_ptr<AccuracyScene> makeAccuracyScene(const AccuracySceneSpec& spec,
                                                 const optics::ScatteringTable& table,
                                                 int gridResolution, int imageSize) {
    const volumes::MemoryBudget budget = volumes::MemoryBudget::system();
    const volumes::Box box{{-1, -1, -1}, {2, 2, 2}};
    scene::DustGeneratorRecipe recipe;
    recipe.resolution = gridResolution;
    recipe.seed = 3;
    // The field the baseline (accuracy/baseline/) was measured on, from before issue 22: 4 octaves
    // of unwarped fBm, no fade at the box's faces, and the contrast of the former
    // density *= 1 + 0.9 * fractal (the 4-octave fractal's RMS is 0.168, so ln density's standard
    // deviation is 0.9 * 0.168 = 0.15; to first order in it the same realization).
    recipe.edgeFalloff = 0.0;
    recipe.noiseRidge = 0.0;
    recipe.noiseWarp = 0.0;
    recipe.noiseOctaves = 4;
    recipe.noisePersistence = 0.5;
    recipe.noiseAmplitude = spec.clumpy ? 0.15 : 0.0;
    recipe.noiseFrequency = 5.0;
    volumes::DustGrid grid = volumes::generateNebula(recipe, box, 1.0, budget);
    constexpr double albedo = 0.6;
    // Scale to the asked τ across: mean σ_sct / a · edge (DESIGN.md: τ_opt = τ_sct / a).
    double mean = 0.0;
    for (float v : grid.values()) mean += double(v);
    mean /= double(grid.values().size());
    const double scale = spec.tauAcross * albedo / (mean * box.size.x);
    for (float& v : grid.values()) v = float(double(v) * scale);
    auto s = std::make_unique<AccuracyScene>();
    s->spec = spec;
    s->pyramid = std::make_unique<volumes::DustPyramid>(std::move(grid), 4, budget);
    const glm::dvec3 star{0.0, 0.0, 0.0};
    s->illumination = std::make_unique<volumes::StarIllumination>(*s->pyramid, star, budget);
    s->scene.dust = s->pyramid.get();
    // A B5V-like colour: bluer than white, so that reddening shows in the channels.
    s->scene.stars.push_back({star, {0.8, 1.0, 1.3}, s->illumination.get()});
    s->scene.optics.albedo = albedo;
    s->scene.optics.extinctionRatio = optics::channelExtinctionRatios(3.1);
    s->scene.optics.table = &table;
    if (spec.inside) {
        // Inside the bubble (radius 0.35 pc), 0.2 pc from the star, looking past it at the cloud:
        // the −z cube face, as a dome frame renders it.
        s->view = render::cubeFaceView({{0.05, 0.08, 0.2}, glm::dmat3(1.0)}, glm::dmat3(1.0),
                                       image::CubeFace::NegZ, imageSize);
    } else {
        s->view =
            render::perspectiveView({{0.0, 0.0, 3.6}, glm::dmat3(1.0)}, 42.0, imageSize, imageSize);
    }
    return s;
}

render::MarchSettings AccuracyConfig::settings(const AccuracyScene& s) const {
    render::MarchSettings m;
    if (preset) {
        m = render::frameMarchSettings(*preset, s.scene, s.view.camera.position);
    } else {
        m = render::presetSettings(scene::QualityPreset::Final);
        m.multiresLevels = fixedMultires;
    }
    // Stars' point images are an exact term both renderers would share (path_tracer.h).
    m.drawStars = false;
    return m;
}

std::vector<AccuracyConfig> accuracyConfigs() {
    std::vector<AccuracyConfig> configs;
    for (auto [name, p] : {std::pair{"draft", scene::QualityPreset::Draft},
                           std::pair{"preview", scene::QualityPreset::Preview},
                           std::pair{"final", scene::QualityPreset::Final}})
        configs.push_back({name, p, 0});
    for (int levels = 0; levels <= 3; ++levels)
        configs.push_back(
            {"final step, fixed multires " + std::to_string(levels), std::nullopt, levels});
    return configs;
}

StarDiscError starDiscError(const image::Image& fast, const ReferenceImage& ref,
                            const render::RenderScene& scene, const render::View& view) {
    StarDiscError out;
    const double R = optics::k_voxelSphereRadius * scene.dust->level(0).voxelLength();
    render::MarchSettings starsOnly;
    image::Image stars(view.width, view.height, {"R", "G", "B"});
    render::drawStarsCpu(scene, view, starsOnly, stars);
    double all = 0.0, num = 0.0, den = 0.0, noise = 0.0;
    double hidden = 0.0, peak = 0.0;
    const glm::dvec3 o = view.camera.position;
    for (int y = 0; y < view.height; ++y)
        for (int x = 0; x < view.width; ++x) {
            const double u = 2.0 * (x + 0.5) / view.width - 1.0,
                         v = 2.0 * (y + 0.5) / view.height - 1.0;
            if (!view.hasRay(u, v)) continue;
            const glm::dvec3 d = view.direction(u, v);
            // b: the distance from the star to the pixel's ray (the star in front of the camera).
            double b = INFINITY;
            for (const render::RenderStar& star : scene.stars) {
                const double t = glm::dot(star.position - o, d);
                if (t > 0) b = std::min(b, glm::length(star.position - o - t * d));
            }
            const double f = fast.at(x, y, 1), r = ref.radiance.at(x, y, 1),
                         s = ref.standardError.at(x, y, 1);
            all += (f - r) * (f - r);
            if (double(stars.at(x, y, 1)) >= 10.0 * r) hidden += (f - r) * (f - r);
            if (b < R) {
                ++out.pixels;
                if (r > peak) {
                    peak = r;
                    out.peakRatio = f / r;
                }
                continue;
            }
            num += (f - r) * (f - r);
            den += r * r;
            noise += s * s;
        }
    out.shareOfSquaredError = all > 0 ? 1.0 - num / all : 0.0;
    out.errorElsewhere = den > 0 ? std::sqrt(num / den) : 0.0;
    out.noiseElsewhere = den > 0 ? std::sqrt(noise / den) : 0.0;
    out.shareUnderStarImage = all > 0 ? hidden / all : 0.0;
    return out;
}

namespace {
double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v.empty() ? 0.0 : v[v.size() / 2];
}
}  // namespace

AccuracyMeasurements measureAccuracy(const MeasureOptions& options) {
    auto log = [&](const std::string& s) {
        if (options.log) options.log(s);
    };
    const AccuracySizes& sizes = options.sizes;
    AccuracyMeasurements out;
    out.sizes = sizes;
    out.seed = options.seed;
    {
        char date[64];
        const std::time_t now = std::time(nullptr);
        std::strftime(date, sizeof date, "%Y-%m-%d %H:%M UTC", std::gmtime(&now));
        out.date = date;
    }

    MeasureCache local;
    MeasureCache& cache = options.cache ? *options.cache : local;
    // The table the fast renderer uses: the scene preparer's grid (τ rows to 10, 72 μ bins).
    optics::ScatteringTableParams tp;
    tp.albedo = 0.6;
    tp.phase = std::make_shared<optics::HenyeyGreenstein>(0.6);
    tp.photons = std::uint64_t(sizes.tablePhotons);
    tp.grid.tauCount = sizes.tableTauRows;
    if (!cache.table) {
        const auto tableStart = std::chrono::steady_clock::now();
        cache.table = optics::computeScatteringTable(tp);
        log("scattering table: " +
            shortNumber(std::chrono::duration<double>(std::chrono::steady_clock::now() - tableStart)
                            .count()) +
            " s");
    }
    const optics::ScatteringTable& table = *cache.table;

    const std::vector<AccuracyConfig> configs = accuracyConfigs();
    const std::vector<AccuracySceneSpec> specs = accuracyScenes();
    for (const AccuracyConfig& c : configs) out.configs.push_back(c.name);
    const color::DisplayTransform display(color::ColorConfig::builtin(),
                                          {.premultipliedAlpha = false});
    std::vector<ReferenceImage>& references = cache.references;
    const bool reuse = !references.empty();
    if (reuse && references.size() != specs.size())
        throw Error("accuracy: " + std::to_string(references.size()) + " references given for " +
                    std::to_string(specs.size()) + " scenes");
    out.results.assign(specs.size(), std::vector<AccuracyMeasurement>(configs.size()));
    for (std::size_t si = 0; si < specs.size(); ++si) {
        out.scenes.push_back(specs[si].name());
        auto scene = makeAccuracyScene(specs[si], table, sizes.gridResolution, sizes.imageSize);
        if (!reuse) {
            references.push_back(renderReference(
                scene->scene, *tp.phase, scene->view,
                {.samplesPerPixel = sizes.samplesPerPixel, .seed = options.seed + si}));
            out.referenceSeconds += references.back().stats.seconds;
            log(specs[si].name() + ": reference " + shortNumber(references.back().stats.seconds) +
                " s");
        }
        const ReferenceImage& ref = references[si];
        std::array<double, 4> depth{};
        for (int l = 0; l < 4; ++l)
            depth[std::size_t(l)] =
                render::levelDepthStats(scene->pyramid->level(l), scene->scene.optics)
                    .weightedVoxelDepth;
        out.levelDepth.push_back(depth);
        for (std::size_t ci = 0; ci < configs.size(); ++ci) {
            render::MarchSettings s = configs[ci].settings(*scene);
            render::RenderScene fastScene = scene->scene;
            if (options.perturbFast) options.perturbFast(fastScene, s);
            std::vector<double> times;
            image::Image img;
            for (int run = 0; run < std::max(1, options.timingRuns); ++run) {
                const auto t0 = std::chrono::steady_clock::now();
                img = render::renderCpu(fastScene, scene->view, s);
                times.push_back(
                    std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0)
                        .count());
            }
            out.results[si][ci] = {compareToReference(img, ref, display),
                                   starDiscError(img, ref, scene->scene, scene->view),
                                   median(times), s.multiresLevels};
        }
    }
    return out;
}

}  // namespace dustdome::accuracy
