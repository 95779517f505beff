// The report's scenes and configurations, and one run that measures every configuration on every
// scene against the reference (docs/accuracy.md "Scenes and method").
#include "dustdome/accuracy/report.h"

#include "dustdome/base/error.h"
#include "dustdome/base/format.h"
#include "dustdome/color/config.h"
#include "dustdome/optics/extinction.h"
#include "dustdome/render/auto_quality.h"
#include "dustdome/render/cpu_renderer.h"
#include "dustdome/render/scene_preparer.h"
#include "dustdome/volumes/generator.h"
#include "dustdome/accuracy/sphere.h"
#include "dustdome/render/multiple_scattering.h"

#include <glm/geometric.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <numbers>
#include <regex>

namespace dustdome::accuracy {

AccuracySizes AccuracySizes::quick() {
    // The full run's scenes, table and so fast images, bit for bit, against a reference of 64
    // paths per pixel instead of 256 (twice the noise): the CI gate checks the very images
    // docs/accuracy.md measures, in about 30 s on 2 quiet cores instead of a few minutes.
    AccuracySizes s;
    s.samplesPerPixel = 64;
    s.referenceNoiseTarget = 0.0;
    s.referenceMaxSamples = s.samplesPerPixel;
    return s;
}

AccuracySizes AccuracySizes::small() {
    AccuracySizes s;
    s.gridResolution = 16;
    s.imageSize = 24;
    s.samplesPerPixel = 16;
    s.tablePhotons = 10000;
    s.tableTauRows = 200;
    s.referenceNoiseTarget = 0.0;
    s.referenceMaxSamples = s.samplesPerPixel;
    return s;
}

bool AccuracySizes::sameFastImages(const AccuracySizes& o) const {
    return gridResolution == o.gridResolution && imageSize == o.imageSize &&
           tablePhotons == o.tablePhotons && tableTauRows == o.tableTauRows;
}

std::string AccuracySizes::describe() const {
    std::string paths = std::to_string(samplesPerPixel) + " reference paths per pixel and channel";
    if (referenceNoiseTarget > 0)
        paths += " and more per scene, up to " + std::to_string(referenceMaxSamples) +
                 ", until the V noise of " + std::to_string(k_coarsePixels) + " × " +
                 std::to_string(k_coarsePixels) + " block means is at most " +
                 shortNumber(100 * referenceNoiseTarget) + "%";
    return std::to_string(gridResolution) + "³ voxels, " + std::to_string(imageSize) +
           "² pixels, " + paths + ", a table of " + std::to_string(tableTauRows) + " τ rows × " +
           std::to_string(tablePhotons) + " photons";
}

std::vector<std::size_t> selectedScenes(const std::string& filter) {
    const std::vector<AccuracySceneSpec> specs = accuracyScenes();
    std::vector<std::size_t> out;
    std::regex re;
    try {
        re = std::regex(filter, std::regex::ECMAScript);
    } catch (const std::regex_error& e) {
        throw Error("accuracy: --scenes '" + filter + "' is not a regular expression: " + e.what());
    }
    for (std::size_t i = 0; i < specs.size(); ++i)
        if (filter.empty() || std::regex_search(specs[i].name(), re)) out.push_back(i);
    if (out.empty()) {
        std::string names;
        for (const AccuracySceneSpec& spec : specs) names += (names.empty() ? "" : ", ") + spec.name();
        throw Error("accuracy: --scenes '" + filter + "' matches no scene (the scenes: " + names + ")");
    }
    return out;
}

std::string AccuracySceneSpec::name() const {
    char tau[32];
    std::snprintf(tau, sizeof tau, "%g", tauAcross);
    if (kind == AccuracySceneKind::Nebula)
        return std::string("tau ") + tau + (clumpy ? " clumpy" : " smooth") +
               (inside ? " inside" : " outside");
    std::string n = std::string(kind == AccuracySceneKind::Sphere ? "sphere" : "half sphere") +
                    " tau " + tau;
    char v[32];
    if (albedo != 0.6) std::snprintf(v, sizeof v, " a %g", albedo), n += v;
    if (g != 0.6) std::snprintf(v, sizeof v, " g %g", g), n += v;
    return n;
}

std::vector<AccuracySceneSpec> accuracyScenes() {
    std::vector<AccuracySceneSpec> specs;
    for (double tau : {0.1, 1.0, 10.0})
        for (bool clumpy : {false, true})
            for (bool inside : {false, true}) specs.push_back({tau, clumpy, inside});
    using K = AccuracySceneKind;
    for (double tau : {0.1, 1.0, 5.0}) specs.push_back({.tauAcross = tau, .kind = K::Sphere});
    specs.push_back({.tauAcross = 1.0, .kind = K::Sphere, .albedo = 1.0});
    // Issue 21 item 4: the forward peak, where 72 equal μ bins made thin dust 2× too bright.
    specs.push_back({.tauAcross = 0.1, .kind = K::Sphere, .g = 0.95});
    specs.push_back({.tauAcross = 1.0, .kind = K::HalfSphere});
    return specs;
}

optics::ScatteringTableParams accuracyTableParams(const AccuracySceneSpec& spec, const AccuracySizes& sizes) {
    if (spec.albedo == 0.6 && spec.g == 0.6) {
        // The scene preparer's grid (τ rows to 10, 72 μ bins): every scene of these optics.
        optics::ScatteringTableParams tp;
        tp.albedo = 0.6;
        tp.phase = std::make_shared<optics::HenyeyGreenstein>(0.6);
        tp.photons = std::uint64_t(sizes.tablePhotons);
        tp.grid.tauCount = sizes.tableTauRows;
        return tp;
    }
    // Only spheres have other optics; their voxels are thin (sphere.h).
    return sphereTableParams(spec.albedo, spec.g, std::uint64_t(sizes.tablePhotons), 5);
}

std::unique_ptr<AccuracyScene> makeAccuracyScene(const AccuracySceneSpec& spec,
                                                 const optics::ScatteringTable& table,
                                                 int gridResolution, int imageSize) {
    const volumes::MemoryBudget budget = volumes::MemoryBudget::system();
    auto s = std::make_unique<AccuracyScene>();
    s->spec = spec;
    s->phase = std::make_shared<optics::HenyeyGreenstein>(spec.g);
    const glm::dvec3 star{0.0, 0.0, 0.0};
    if (spec.kind != AccuracySceneKind::Nebula) {
        // sphere.h's sphere and view (renderSphereEscape): radius 0.9 pc, V-band τ_sct per pc
        // a τ / R, a luminosity of 1 in every channel, seen from 40 pc on +z in a square view
        // that just frames the box.
        constexpr double radius = 0.9, D = 40.0;
        s->pyramid = uniformSpherePyramid(gridResolution, radius, spec.albedo * spec.tauAcross / radius,
                                          spec.kind == AccuracySceneKind::HalfSphere);
        s->illumination = std::make_unique<volumes::StarIllumination>(*s->pyramid, star, budget);
        s->scene.dust = s->pyramid.get();
        s->scene.stars.push_back({star, {1.0, 1.0, 1.0}, s->illumination.get()});
        const double fov = 2.0 * std::atan(1.0 / (D - 1.0)) * 180.0 / std::numbers::pi;
        s->view = render::perspectiveView({{0.0, 0.0, D}, glm::dmat3(1.0)}, fov, imageSize, imageSize);
    } else {
        const volumes::Box box{{-1, -1, -1}, {2, 2, 2}};
        scene::DustGeneratorRecipe recipe;
        recipe.resolution = gridResolution;
        recipe.seed = 3;
        // The field the baseline (accuracy/baseline/) was measured on, from before issue 22: 4
        // octaves of unwarped fBm, no fade at the box's faces, and the contrast of the former
        // density *= 1 + 0.9 * fractal (the 4-octave fractal's RMS is 0.168, so ln density's
        // standard deviation is 0.9 * 0.168 = 0.15; to first order in it the same realization).
        recipe.edgeFalloff = 0.0;
        recipe.noiseRidge = 0.0;
        recipe.noiseWarp = 0.0;
        recipe.noiseOctaves = 4;
        recipe.noisePersistence = 0.5;
        recipe.noiseAmplitude = spec.clumpy ? 0.15 : 0.0;
        recipe.noiseFrequency = 5.0;
        volumes::DustGrid grid = volumes::generateNebula(recipe, box, 1.0, budget);
        // Scale to the asked τ across: mean σ_sct / a · edge (DESIGN.md: τ_opt = τ_sct / a).
        double mean = 0.0;
        for (float v : grid.values()) mean += double(v);
        mean /= double(grid.values().size());
        const double scale = spec.tauAcross * spec.albedo / (mean * box.size.x);
        for (float& v : grid.values()) v = float(double(v) * scale);
        s->pyramid = std::make_unique<volumes::DustPyramid>(std::move(grid), 4, budget);
        s->illumination = std::make_unique<volumes::StarIllumination>(*s->pyramid, star, budget);
        s->scene.dust = s->pyramid.get();
        // A B5V-like colour: bluer than white, so that reddening shows in the channels.
        s->scene.stars.push_back({star, {0.8, 1.0, 1.3}, s->illumination.get()});
        if (spec.inside) {
            // Inside the bubble (radius 0.35 pc), 0.2 pc from the star, looking past it at the
            // cloud: the −z cube face, as a dome frame renders it.
            s->view = render::cubeFaceView({{0.05, 0.08, 0.2}, glm::dmat3(1.0)}, glm::dmat3(1.0),
                                           image::CubeFace::NegZ, imageSize);
        } else {
            s->view = render::perspectiveView({{0.0, 0.0, 3.6}, glm::dmat3(1.0)}, 42.0, imageSize,
                                              imageSize);
        }
    }
    s->scene.optics.albedo = spec.albedo;
    s->scene.optics.extinctionRatio = optics::channelExtinctionRatios(3.1);
    s->scene.optics.table = &table;
    return s;
}

render::MarchSettings AccuracyConfig::settings(const render::RenderScene& scene,
                                               const glm::dvec3& camera) const {
    render::MarchSettings m;
    if (preset) {
        m = render::frameMarchSettings(*preset, scene, camera);
    } else {
        m = render::presetSettings(scene::QualityPreset::Final);
        m.multiresLevels = fixedMultires;
    }
    // Stars' point images are an exact term both renderers would share (path_tracer.h).
    m.drawStars = false;
    return m;
}

std::vector<AccuracyConfig> accuracyConfigs() {
    using MS = scene::MultipleScattering;
    std::vector<AccuracyConfig> configs;
    for (MS method : {MS::Hierarchy, MS::Object})
        for (auto [name, p] : {std::pair{"draft", scene::QualityPreset::Draft},
                               std::pair{"preview", scene::QualityPreset::Preview},
                               std::pair{"final", scene::QualityPreset::Final}})
            configs.push_back({std::string(name) + " " + std::string(scene::toString(method)), p, 0, method});
    for (int levels = 0; levels <= 3; ++levels)
        configs.push_back({"final step, fixed multires " + std::to_string(levels), std::nullopt,
                           levels, MS::Hierarchy});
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

namespace {

// The object-space solution of a scene for a preset, solved once per dust, optics and preset
// (MeasureCache::multiple). dustKey names the dust (the inside and outside views of a nebula
// share it).
const render::MultipleScattering& objectSource(MeasureCache& cache, const std::string& dustKey,
                                               const render::RenderScene& scene,
                                               const optics::PhaseFunction& phase,
                                               scene::QualityPreset preset, double* seconds) {
    std::string key = dustKey + "|" + std::string(scene::toString(preset));
    char v[160];
    const render::RenderOptics& o = scene.optics;
    std::snprintf(v, sizeof v, "|%.17g|%.17g|%.17g|%.17g|%.17g", o.albedo, o.densityScale,
                  o.extinctionRatio.r, o.extinctionRatio.g, o.extinctionRatio.b);
    key += v;
    for (const render::RenderStar& st : scene.stars) {
        std::snprintf(v, sizeof v, "|%.17g,%.17g,%.17g", st.luminosity.r, st.luminosity.g,
                      st.luminosity.b);
        key += v;
    }
    auto& slot = cache.multiple[key];
    if (!slot) {
        render::MultipleScatteringStats stats;
        slot = std::make_unique<render::MultipleScattering>(render::computeMultipleScattering(
            scene, phase, render::multipleScatteringParams(preset), &stats));
        cache.multipleSeconds[key] = stats.seconds;
    }
    *seconds = cache.multipleSeconds[key];
    return *slot;
}

// The escaping fraction an image of a sphere scene shows (sphere.h, renderSphereEscape): by
// spherical symmetry 4π D² F / L with the flux F = Σ I Ω over the pixels and L = 1; channel V.
// With the pixels' standard errors when given (independent pixels).
std::pair<double, double> imageEscaped(const image::Image& img, const image::Image* error,
                                       const render::View& view) {
    const double D = glm::length(view.camera.position);
    double sum = 0.0, var = 0.0;
    for (int y = 0; y < img.height; ++y)
        for (int x = 0; x < img.width; ++x) {
            const double omega = view.pixelSolidAngle(x, y);
            sum += double(img.at(x, y, 1)) * omega;
            if (error) var += std::pow(double(error->at(x, y, 1)) * omega, 2);
        }
    const double k = 4.0 * std::numbers::pi * D * D;
    return {k * sum, k * std::sqrt(var)};
}

// The means of k × k blocks of an image (its sides divisible by k).
image::Image blockMeans(const image::Image& img, int k) {
    image::Image out(img.width / k, img.height / k, {"R", "G", "B"});
    for (int y = 0; y < out.height; ++y)
        for (int x = 0; x < out.width; ++x)
            for (std::size_t c = 0; c < 3; ++c) {
                double sum = 0.0;
                for (int j = 0; j < k; ++j)
                    for (int i = 0; i < k; ++i) sum += double(img.at(x * k + i, y * k + j, c));
                out.at(x, y, c) = float(sum / (k * k));
            }
    return out;
}

// The reference's block means, their standard errors those of means of independent pixels:
// √(Σ σ²)/k².
ReferenceImage blockMeans(const ReferenceImage& ref, int k) {
    ReferenceImage out;
    out.radiance = blockMeans(ref.radiance, k);
    out.standardError = image::Image(out.radiance.width, out.radiance.height, {"R", "G", "B"});
    for (int y = 0; y < out.radiance.height; ++y)
        for (int x = 0; x < out.radiance.width; ++x)
            for (std::size_t c = 0; c < 3; ++c) {
                double var = 0.0;
                for (int j = 0; j < k; ++j)
                    for (int i = 0; i < k; ++i)
                        var += std::pow(double(ref.standardError.at(x * k + i, y * k + j, c)), 2);
                out.standardError.at(x, y, c) = float(std::sqrt(var) / (k * k));
            }
    out.stats = ref.stats;
    return out;
}

}  // namespace

NoiseTarget AccuracySizes::referenceTarget() const {
    NoiseTarget t;
    t.firstSamples = samplesPerPixel;
    // No target: one pass of samplesPerPixel (the loop ends at maxSamples).
    t.relative = referenceNoiseTarget > 0 ? referenceNoiseTarget : 1.0;
    t.maxSamples = referenceNoiseTarget > 0 ? referenceMaxSamples : samplesPerPixel;
    // The noise the report resolves the 3% target with (docs/accuracy.md "Final against the 3%
    // target"): V in the block means, whose standard errors are those of means of independent
    // pixels.
    t.measure = [](const ReferenceImage& ref) { return referenceNoise(blockMeans(ref, k_coarsePixels), 1); };
    t.stopWhenOutOfReach = true;
    // The report seeds scene i with seed + i (fewer than 1000 scenes): pass p draws at + 1000 p.
    t.seedStride = 1000;
    return t;
}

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
    const std::vector<AccuracyConfig> configs = accuracyConfigs();
    const std::vector<AccuracySceneSpec> allSpecs = accuracyScenes();
    const std::vector<std::size_t> selected = selectedScenes(options.sceneFilter);
    // The tables the fast renderer uses, per optics (accuracyTableParams).
    auto tableFor = [&](const AccuracySceneSpec& spec) -> const optics::ScatteringTable& {
        const bool main = spec.albedo == 0.6 && spec.g == 0.6;
        std::optional<optics::ScatteringTable>* slot = main ? &cache.table : nullptr;
        if (main ? cache.table.has_value() : cache.otherTables.contains({spec.albedo, spec.g}))
            return main ? *cache.table : cache.otherTables.at({spec.albedo, spec.g});
        const auto tableStart = std::chrono::steady_clock::now();
        optics::ScatteringTable t = optics::computeScatteringTable(accuracyTableParams(spec, sizes));
        log("scattering table a " + shortNumber(spec.albedo) + " g " + shortNumber(spec.g) + ": " +
            shortNumber(std::chrono::duration<double>(std::chrono::steady_clock::now() - tableStart).count()) +
            " s");
        if (slot) return slot->emplace(std::move(t));
        return cache.otherTables.emplace(std::pair{spec.albedo, spec.g}, std::move(t)).first->second;
    };

    for (const AccuracyConfig& c : configs) out.configs.push_back(c.name);
    const color::DisplayTransform display(color::ColorConfig::builtin(),
                                          {.premultipliedAlpha = false});
    std::vector<ReferenceImage>& references = cache.references;
    const bool reuse = !references.empty();
    if (reuse && references.size() != selected.size())
        throw Error("accuracy: " + std::to_string(references.size()) + " references given for " +
                    std::to_string(selected.size()) + " scenes");
    const NoiseTarget target = sizes.referenceTarget();
    out.results.assign(selected.size(), std::vector<AccuracyMeasurement>(configs.size()));
    for (std::size_t si = 0; si < selected.size(); ++si) {
        const AccuracySceneSpec& spec = allSpecs[selected[si]];
        out.scenes.push_back(spec.name());
        auto scene = makeAccuracyScene(spec, tableFor(spec), sizes.gridResolution, sizes.imageSize);
        if (!reuse) {
            // The scene's seed by its place in the full list, so that a filtered run draws the
            // full run's reference.
            std::vector<std::pair<int, double>> passes;
            const ProgressiveReference r = renderReferenceToNoise(
                scene->scene, *scene->phase, scene->view,
                {.samplesPerPixel = sizes.samplesPerPixel, .seed = options.seed + selected[si]}, target,
                [&](int paths, double noise) {
                    passes.emplace_back(paths, noise);
                    log(spec.name() + ": reference " + std::to_string(paths) + " paths, V noise in " +
                        std::to_string(k_coarsePixels) + "² blocks " + shortNumber(100 * noise) + "%");
                });
            references.push_back(r.image);
            cache.referencePaths.push_back(r.samplesPerPixel);
            cache.referenceOutOfReach.push_back(r.outOfReach);
            cache.referencePasses.push_back(passes);
            log(spec.name() + ": reference " + shortNumber(r.image.stats.seconds) + " s" +
                (r.outOfReach ? " (the noise target is out of reach within " +
                                    std::to_string(target.maxSamples) + " paths)"
                              : ""));
        }
        const ReferenceImage& ref = references[si];
        out.referencePaths.push_back(cache.referencePaths[si]);
        out.referenceOutOfReach.push_back(cache.referenceOutOfReach[si]);
        out.referencePasses.push_back(cache.referencePasses[si]);
        out.referenceSceneSeconds.push_back(ref.stats.seconds);
        out.referenceSeconds += ref.stats.seconds;
        const ReferenceImage coarseRef = blockMeans(ref, k_coarsePixels);
        const bool sphere = spec.kind == AccuracySceneKind::Sphere;
        {
            const auto [e, se] = sphere ? imageEscaped(ref.radiance, &ref.standardError, scene->view)
                                        : std::pair{0.0, 0.0};
            out.referenceEscaped.push_back(e);
            out.referenceEscapedError.push_back(se);
            std::pair<double, double> exact{0.0, 0.0};
            if (sphere) {
                auto it = cache.exactEscaped.find(spec.name());
                if (it == cache.exactEscaped.end()) {
                    // The V band sees the radial depth k_V τ (k_V = 1 by the definition of k).
                    const optics::Rgb k = optics::channelExtinctionRatios(3.1);
                    const SphereResult r = simulateSphere(
                        {.opticalDepth = k.g * spec.tauAcross, .albedo = spec.albedo, .phase = scene->phase.get()},
                        1u << 21, 11);
                    it = cache.exactEscaped.emplace(spec.name(), std::pair{r.escapedScattered, r.escapedScatteredError})
                             .first;
                }
                exact = it->second;
            }
            out.exactEscaped.push_back(exact.first);
            out.exactEscapedError.push_back(exact.second);
            std::pair<double, double> area{0.0, 0.0};
            if (sphere) {
                auto it = cache.areaEscaped.find(spec.name());
                if (it == cache.areaEscaped.end()) {
                    // As many paths as the scene's reference took (the noise target's count),
                    // seeds apart from its passes' (seed + scene + 1000 · pass).
                    const ReferenceImage a = renderReference(
                        scene->scene, *scene->phase, scene->view,
                        {.samplesPerPixel = cache.referencePaths[si],
                         .seed = options.seed + 500 + selected[si],
                         .pixelArea = true});
                    log(spec.name() + ": reference over the pixels' areas " + shortNumber(a.stats.seconds) + " s");
                    it = cache.areaEscaped.emplace(spec.name(), imageEscaped(a.radiance, &a.standardError, scene->view))
                             .first;
                }
                area = it->second;
            }
            out.areaEscaped.push_back(area.first);
            out.areaEscapedError.push_back(area.second);
        }
        std::array<double, 4> depth{};
        for (int l = 0; l < 4; ++l)
            depth[std::size_t(l)] =
                render::levelDepthStats(scene->pyramid->level(l), scene->scene.optics)
                    .weightedVoxelDepth;
        out.levelDepth.push_back(depth);
        // The dust this scene shares with others: a nebula's inside and outside views.
        AccuracySceneSpec dust = spec;
        dust.inside = false;
        const std::string dustKey = dust.name() + "|" + std::to_string(sizes.gridResolution);
        for (std::size_t ci = 0; ci < configs.size(); ++ci) {
            const AccuracyConfig& config = configs[ci];
            const bool object = config.method == scene::MultipleScattering::Object;
            render::RenderScene fastScene = scene->scene;
            double solveSeconds = 0.0;
            if (object)
                fastScene.multipleScattering =
                    &objectSource(cache, dustKey, fastScene, *scene->phase, *config.preset, &solveSeconds);
            render::MarchSettings s = config.settings(fastScene, scene->view.camera.position);
            if (options.perturbFast) {
                options.perturbFast(fastScene, s);
                // The source solved for what the fault changed (luminosity, albedo), as the
                // frame pipeline would (ScenePreparer's key).
                if (object)
                    fastScene.multipleScattering = &objectSource(cache, dustKey, fastScene, *scene->phase,
                                                                 *config.preset, &solveSeconds);
            }
            std::vector<double> times;
            image::Image img;
            for (int run = 0; run < std::max(1, options.timingRuns); ++run) {
                const auto t0 = std::chrono::steady_clock::now();
                img = render::renderCpu(fastScene, scene->view, s);
                times.push_back(
                    std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0)
                        .count());
            }
            AccuracyMeasurement& m = out.results[si][ci];
            m.error = compareToReference(img, ref, display);
            m.starDisc = starDiscError(img, ref, scene->scene, scene->view);
            {
                double f = 0.0, r = 0.0;
                for (int y = 0; y < img.height; ++y)
                    for (int x = 0; x < img.width; ++x) f += double(img.at(x, y, 1)), r += double(ref.radiance.at(x, y, 1));
                m.fluxRatio = r > 0 ? f / r : 0.0;
            }
            m.ms = median(times);
            m.levels = s.multiresLevels;
            m.solveSeconds = solveSeconds;
            m.coarse = compareToReference(blockMeans(img, k_coarsePixels), coarseRef, display);
            if (sphere) m.escaped = imageEscaped(img, nullptr, scene->view).first;
        }
    }
    return out;
}

}  // namespace dustdome::accuracy
