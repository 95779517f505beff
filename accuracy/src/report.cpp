#include "dustdome/accuracy/report.h"

#include "dustdome/accuracy/slab.h"
#include "dustdome/base/atomic_file.h"
#include "dustdome/base/error.h"
#include "dustdome/color/config.h"
#include "dustdome/optics/extinction.h"
#include "dustdome/render/auto_quality.h"
#include "dustdome/render/cpu_renderer.h"
#include "dustdome/render/scene_preparer.h"
#include "dustdome/volumes/generator.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <ctime>
#include <numeric>
#include <sstream>

namespace dustdome::accuracy {

namespace {

// printf-style formatting of one number (a checked format: -Wformat=2 wants it visible).
__attribute__((format(printf, 1, 0))) std::string vfmt(const char* f, ...) {
    char buf[64];
    va_list args;
    va_start(args, f);
    std::vsnprintf(buf, sizeof buf, f, args);
    va_end(args);
    return buf;
}
#define fmt(f, v) vfmt(f, double(v))
std::string pct(double v) { return fmt(v < 0.001 ? "%.3f%%" : "%.2f%%", 100.0 * v); }

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v.empty() ? 0.0 : v[v.size() / 2];
}

}  // namespace

ImageError compareToReference(const image::Image& fast, const ReferenceImage& ref,
                              const color::DisplayTransform& display) {
    if (fast.width != ref.radiance.width || fast.height != ref.radiance.height || fast.channelCount() < 3)
        throw Error("accuracy: the fast image is " + std::to_string(fast.width) + "x" + std::to_string(fast.height) +
                    ", the reference " + std::to_string(ref.radiance.width) + "x" + std::to_string(ref.radiance.height));
    ImageError e;
    double num[3] = {}, den[3] = {}, noise[3] = {}, meanG = 0.0;
    const std::size_t n = std::size_t(fast.width) * std::size_t(fast.height);
    for (std::size_t p = 0; p < n; ++p)
        for (std::size_t c = 0; c < 3; ++c) {
            const double f = fast.pixels[p * fast.channelCount() + c], r = ref.radiance.pixels[p * 3 + c];
            const double s = ref.standardError.pixels[p * 3 + c];
            num[c] += (f - r) * (f - r);
            den[c] += r * r;
            noise[c] += s * s;
            if (c == 1) meanG += r / double(n);
        }
    for (int c = 0; c < 3; ++c) {
        e.channel[c] = den[c] > 0 ? std::sqrt(num[c] / den[c]) : 0.0;
        e.noise[c] = den[c] > 0 ? std::sqrt(noise[c] / den[c]) : 0.0;
    }
    // Display: the same exposure for both, chosen from the reference (mean V radiance → 0.18).
    image::Image a(fast.width, fast.height, {"R", "G", "B"}), b = ref.radiance;
    for (std::size_t p = 0; p < n; ++p)
        for (std::size_t c = 0; c < 3; ++c) a.pixels[p * 3 + c] = fast.pixels[p * fast.channelCount() + c];
    const float gain = meanG > 0 ? float(0.18 / meanG) : 1.0f;
    for (float& v : a.pixels) v *= gain;
    for (float& v : b.pixels) v *= gain;
    display.apply(a);
    display.apply(b);
    double dn = 0.0, dd = 0.0;
    for (std::size_t i = 0; i < a.pixels.size(); ++i) {
        dn += double(a.pixels[i] - b.pixels[i]) * double(a.pixels[i] - b.pixels[i]);
        dd += double(b.pixels[i]) * double(b.pixels[i]);
    }
    e.display = dd > 0 ? std::sqrt(dn / dd) : 0.0;
    return e;
}

std::string AccuracySceneSpec::name() const {
    return "tau " + fmt("%g", tauAcross) + (clumpy ? " clumpy" : " smooth") + (inside ? " inside" : " outside");
}

std::unique_ptr<AccuracyScene> makeAccuracyScene(const AccuracySceneSpec& spec, const optics::ScatteringTable& table,
                                                 int gridResolution, int imageSize) {
    const volumes::MemoryBudget budget = volumes::MemoryBudget::system();
    const volumes::Box box{{-1, -1, -1}, {2, 2, 2}};
    scene::DustGeneratorRecipe recipe;
    recipe.resolution = gridResolution;
    recipe.seed = 3;
    recipe.noiseAmplitude = spec.clumpy ? 0.9 : 0.0;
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
        s->view = render::cubeFaceView({{0.05, 0.08, 0.2}, glm::dmat3(1.0)}, glm::dmat3(1.0), image::CubeFace::NegZ, imageSize);
    } else {
        s->view = render::perspectiveView({{0.0, 0.0, 3.6}, glm::dmat3(1.0)}, 42.0, imageSize, imageSize);
    }
    return s;
}

namespace {

struct Config {
    std::string name;
    render::MarchSettings settings;
    bool preset = false;  // a quality preset (plotted and summarised)
};

struct Measurement {
    ImageError error;
    double ms = 0.0;
    int levels = 0;
};

std::string slabSection(bool quick, const std::function<void(const std::string&)>& log) {
    struct Row {
        const char* phase;
        double g, a, tau, mu0, R, T;
    };
    const Row rows[] = {{"HG g = 0.75", 0.75, 1.0, 1.0, 1.0, 0.078742, 0.553379},
                        {"HG g = 0.75", 0.75, 1.0, 8.0, 1.0, 0.506418, 0.493247},
                        {"isotropic", 0.0, 0.2, 32.0, 0.1, 0.082661, -1},
                        {"isotropic", 0.0, 1.0, 32.0, 0.1, 0.978453, 0.021548},
                        {"isotropic, semi-infinite", 0.0, 0.6, 200.0, 1.0, 0.15541, -1},
                        {"isotropic, semi-infinite", 0.0, 0.9, 200.0, 1.0, 0.41495, -1}};
    const std::uint64_t photons = quick ? (1u << 17) : (1u << 23);
    std::ostringstream md;
    md << "| phase | a | τ | μ0 | R (MC ± σ) | R ref | R dev | T diffuse (MC ± σ) | T ref | T dev | R+T+T_direct | s |\n"
       << "|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    for (const Row& r : rows) {
        const optics::HenyeyGreenstein phase(r.g);
        const SlabResult s = simulateSlab({.opticalDepth = r.tau, .albedo = r.a, .phase = &phase, .mu0 = r.mu0}, photons, 1);
        if (log) log("slab " + std::string(r.phase) + " tau " + fmt("%g", r.tau) + ": " + fmt("%.1f s", s.seconds));
        md << "| " << r.phase << " | " << r.a << " | " << r.tau << " | " << r.mu0 << " | " << fmt("%.6f", s.reflected)
           << " ± " << fmt("%.6f", s.reflectedError) << " | " << r.R << " | " << pct(s.reflected / r.R - 1.0) << " | ";
        if (r.T >= 0)
            md << fmt("%.6f", s.transmittedDiffuse) << " ± " << fmt("%.6f", s.transmittedDiffuseError) << " | " << r.T
               << " | " << pct(s.transmittedDiffuse / r.T - 1.0) << " | ";
        else
            md << fmt("%.6f", s.transmittedDiffuse) << " | — | — | ";
        md << fmt("%.6f", s.reflected + s.transmittedDiffuse + s.transmittedDirect) << " | " << fmt("%.1f", s.seconds) << " |\n";
    }
    md << "\n" << photons << " photons per problem (" << (quick ? "the quick count" : "the full count")
       << "); dev = MC / reference − 1. At a = 1 R + T + T_direct = 1 photon by photon.\n";
    return md.str();
}

std::string svgPlot(const std::vector<std::pair<std::string, std::pair<double, double>>>& points,
                    const std::vector<std::pair<std::string, std::pair<double, double>>>& sweep) {
    // Log-log axes: time per frame (ms) against display-image relative RMS error.
    double xmin = 1e30, xmax = 0, ymin = 1e30, ymax = 0;
    for (const auto* set : {&points, &sweep})
        for (const auto& [name, p] : *set) {
            xmin = std::min(xmin, p.first), xmax = std::max(xmax, p.first);
            ymin = std::min(ymin, p.second), ymax = std::max(ymax, p.second);
        }
    const double lx0 = std::floor(std::log10(std::max(xmin, 1e-3))), lx1 = std::ceil(std::log10(std::max(xmax, 1e-3)) + 1e-9);
    const double ly0 = std::floor(std::log10(std::max(ymin, 1e-5)) - 0.3), ly1 = std::ceil(std::log10(std::max(ymax, 1e-5)) + 1e-9);
    const double W = 640, H = 420, L = 70, R = 20, T = 30, B = 50;
    auto X = [&](double v) { return L + (std::log10(std::max(v, 1e-3)) - lx0) / std::max(lx1 - lx0, 1.0) * (W - L - R); };
    auto Y = [&](double v) { return H - B - (std::log10(std::max(v, 1e-5)) - ly0) / std::max(ly1 - ly0, 1.0) * (H - T - B); };
    std::ostringstream s;
    s << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << W << "\" height=\"" << H << "\" font-family=\"sans-serif\" font-size=\"12\">\n";
    s << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
    s << "<text x=\"" << W / 2 << "\" y=\"18\" text-anchor=\"middle\">Fast renderer: display-image error vs CPU time per frame (mean over scenes)</text>\n";
    for (double e = lx0; e <= lx1; e += 1) {
        s << "<line x1=\"" << X(std::pow(10, e)) << "\" y1=\"" << T << "\" x2=\"" << X(std::pow(10, e)) << "\" y2=\"" << H - B << "\" stroke=\"#ddd\"/>\n";
        s << "<text x=\"" << X(std::pow(10, e)) << "\" y=\"" << H - B + 16 << "\" text-anchor=\"middle\">" << fmt("%g", std::pow(10, e)) << "</text>\n";
    }
    for (double e = ly0; e <= ly1; e += 1) {
        s << "<line x1=\"" << L << "\" y1=\"" << Y(std::pow(10, e)) << "\" x2=\"" << W - R << "\" y2=\"" << Y(std::pow(10, e)) << "\" stroke=\"#ddd\"/>\n";
        s << "<text x=\"" << L - 6 << "\" y=\"" << Y(std::pow(10, e)) + 4 << "\" text-anchor=\"end\">" << fmt("%g", 100 * std::pow(10, e)) << "%</text>\n";
    }
    s << "<text x=\"" << W / 2 << "\" y=\"" << H - 12 << "\" text-anchor=\"middle\">time per frame (ms, CPU renderer, report resolution)</text>\n";
    s << "<text x=\"16\" y=\"" << H / 2 << "\" transform=\"rotate(-90 16 " << H / 2 << ")\" text-anchor=\"middle\">relative RMS error (display)</text>\n";
    for (const auto& [name, p] : sweep) {
        const bool automatic = name.find("auto") != std::string::npos;  // the proposal: blue
        s << "<circle cx=\"" << X(p.first) << "\" cy=\"" << Y(p.second) << "\" r=\"" << (automatic ? 5 : 3) << "\" fill=\""
          << (automatic ? "#36c" : "#999") << "\"/><text x=\"" << X(p.first) + 5 << "\" y=\"" << Y(p.second) + 14 << "\" fill=\""
          << (automatic ? "#236" : "#777") << "\" font-size=\"10\">" << name << "</text>\n";
    }
    for (const auto& [name, p] : points)
        s << "<circle cx=\"" << X(p.first) << "\" cy=\"" << Y(p.second) << "\" r=\"5\" fill=\"#c33\"/><text x=\"" << X(p.first) + 7
          << "\" y=\"" << Y(p.second) - 6 << "\" fill=\"#a22\">" << name << "</text>\n";
    s << "</svg>\n";
    return s.str();
}

}  // namespace

std::string writeAccuracyReport(const ReportOptions& options) {
    const bool quick = options.quick;
    auto log = [&](const std::string& s) {
        if (options.log) options.log(s);
    };
    const int gridResolution = quick ? 16 : 32, imageSize = quick ? 24 : 48, spp = quick ? 16 : 256;
    const int timingRuns = quick ? 1 : 3;
    const auto started = std::chrono::steady_clock::now();

    std::ostringstream md;
    md << "# Accuracy: the fast renderer against an exact reference\n\n"
       << "Generated by `dustdome accuracy report" << (quick ? " --quick" : "") << "` (accuracy/src/report.cpp); "
       << "do not edit by hand. Issue 10.\n\n";
    char date[64];
    const std::time_t now = std::time(nullptr);
    std::strftime(date, sizeof date, "%Y-%m-%d %H:%M UTC", std::gmtime(&now));
    md << "Run: " << date << (quick ? ", quick sizes (CI smoke run: the numbers are noisy)" : ", full sizes") << ".\n\n";

    md << "## The reference\n\n"
       << "`accuracy::renderReference` (accuracy/include/dustdome/accuracy/path_tracer.h) is a CPU Monte-Carlo "
          "volumetric path tracer that solves the full radiative transfer equation in the scenes the fast renderer "
          "takes (`render::RenderScene`): backward paths from the camera per channel, delta tracking through the "
          "trilinear dust grid against a global majorant, next-event estimation to every point star at the tentative "
          "collisions with ratio-tracked transmittance, phase sampling by the scene's phase function, Russian roulette. "
          "Point stars can only be reached by connecting to them, which is why the scheme is backward with "
          "next-event estimation rather than forward photons (which would need a biased density estimate at the "
          "camera). It has no step size, no voxel table, no pyramid: the fast renderer's approximations are what "
          "it measures. Deterministic for a seed whatever the thread count (a random stream per pixel and channel). "
          "The scheme is argued in the header, path_tracer.h.\n\n";

    md << "## Validation: plane-parallel slabs\n\n"
       << "The same transport kernels (accuracy/src/transport.h) against shared/DESIGN.md's van de Hulst / DISORT "
          "values. CI (`accuracy_tests`, ReferenceSlab.*) runs 2^18-2^19 photons with 4σ tolerances.\n\n";
    md << slabSection(quick, log) << "\n";

    // The table the fast renderer uses: the scene preparer's grid (1000 τ rows to 10, 72 μ bins).
    optics::ScatteringTableParams tp;
    tp.albedo = 0.6;
    tp.phase = std::make_shared<optics::HenyeyGreenstein>(0.6);
    tp.photons = quick ? 10000 : 100000;
    if (quick) tp.grid.tauCount = 200;
    log("scattering table");
    const optics::ScatteringTable table = optics::computeScatteringTable(tp);

    std::vector<Config> configs;
    for (auto [name, p] : {std::pair{"draft", scene::QualityPreset::Draft}, std::pair{"preview", scene::QualityPreset::Preview},
                           std::pair{"final", scene::QualityPreset::Final}}) {
        render::MarchSettings s = render::presetSettings(p);
        s.drawStars = false;
        configs.push_back({name, s, true});
    }
    for (int levels = 0; levels <= 3; ++levels) {
        render::MarchSettings s = render::presetSettings(scene::QualityPreset::Final);
        s.drawStars = false;
        s.multiresLevels = levels;
        configs.push_back({"final, multires " + std::to_string(levels), s, false});
    }
    const std::size_t autoIndex = configs.size();
    {
        render::MarchSettings s = render::presetSettings(scene::QualityPreset::Final);
        s.drawStars = false;
        configs.push_back({"final, auto levels", s, false});
    }

    const color::DisplayTransform display(color::ColorConfig::builtin(), {.premultipliedAlpha = false});
    std::vector<AccuracySceneSpec> specs;
    for (double tau : {0.1, 1.0, 10.0})
        for (bool clumpy : {false, true})
            for (bool inside : {false, true}) specs.push_back({tau, clumpy, inside});

    std::vector<std::vector<Measurement>> results(specs.size(), std::vector<Measurement>(configs.size()));
    std::vector<ReferenceImage> references;
    double referenceSeconds = 0.0;
    std::ostringstream depthTable;
    depthTable << "| scene | weighted voxel τ_sct (B) level 0 / 1 / 2 / 3 | auto levels |\n|---|---|---|\n";
    for (std::size_t si = 0; si < specs.size(); ++si) {
        auto scene = makeAccuracyScene(specs[si], table, gridResolution, imageSize);
        const ReferenceImage ref = renderReference(scene->scene, *tp.phase, scene->view, {.samplesPerPixel = spp, .seed = 1 + si});
        referenceSeconds += ref.stats.seconds;
        log(specs[si].name() + ": reference " + fmt("%.1f s", ref.stats.seconds));
        depthTable << "| " << specs[si].name() << " | ";
        for (int l = 0; l < 4; ++l)
            depthTable << (l ? " / " : "") << fmt("%.3g", render::levelDepthStats(scene->pyramid->level(l), scene->scene.optics).weightedVoxelDepth);
        for (std::size_t ci = 0; ci < configs.size(); ++ci) {
            render::MarchSettings s = configs[ci].settings;
            if (ci == autoIndex) s = render::autoMarchSettings(s, scene->scene, scene->view.camera.position);
            std::vector<double> times;
            image::Image img;
            for (int run = 0; run < timingRuns; ++run) {
                const auto t0 = std::chrono::steady_clock::now();
                img = render::renderCpu(scene->scene, scene->view, s);
                times.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
            }
            results[si][ci] = {compareToReference(img, ref, display), median(times), s.multiresLevels};
        }
        depthTable << " | " << results[si][autoIndex].levels << " |\n";
    }

    md << "## Scenes and method\n\n"
       << "Generated nebulae (paper 000 section 4.3, `volumes::generateNebula`, the default recipe) in a 2 pc box, "
       << gridResolution << "³ voxels, 4 pyramid levels, one star (Φ = (0.8, 1, 1.3)) at the bubble's centre, albedo 0.6, "
          "HG g = 0.6, R_V = 3.1. τ across: the mean V-band extinction optical depth along the box's edge (mean σ_sct/a · 2 pc): "
          "0.1, 1, 10. Smooth: no noise; clumpy: Perlin amplitude 0.9, 5 cycles per box. Outside: perspective 42° from "
          "3.6 pc; inside: the −z cube face from inside the bubble, 0.2 pc from the star. Images "
       << imageSize << "² pixels; reference " << spp << " paths per pixel and channel (" << fmt("%.0f", referenceSeconds)
       << " s for all scenes). Stars' point images are off in both (an exact term the renderers share). The fast renderer "
          "is `render::renderCpu` (the GPU path agrees with it to ~1e-6 on llvmpipe, docs/rendering.md) with the "
          "scene preparer's table grid (1000 τ rows to τ = 10, 72 μ bins, "
       << tp.photons << " photons per row).\n\n"
       << "Error: relative RMS over the pixels, sqrt(Σ(fast − ref)²/Σ ref²), per channel (R, V, B bands) and of the "
          "display images (built-in OCIO config, default display and view, the same exposure for both: the "
          "reference's mean V radiance at 0.18). noise: the reference's own standard error on the same scale "
          "(an error near it is not resolved). Time: `renderCpu` wall time per frame at this size, median of "
       << timingRuns << " runs, on the shared 2-core machine (noisy; compare ratios within this table).\n\n";

    // Per-scene tables.
    md << "## Error per scene and configuration\n\n";
    for (std::size_t si = 0; si < specs.size(); ++si) {
        md << "### " << specs[si].name() << "\n\n| configuration | R | V | B | display | noise (V) | ms/frame |\n|---|---|---|---|---|---|---|\n";
        for (std::size_t ci = 0; ci < configs.size(); ++ci) {
            const Measurement& m = results[si][ci];
            md << "| " << configs[ci].name << (ci == autoIndex ? " (" + std::to_string(m.levels) + ")" : "") << " | "
               << pct(m.error.channel[0]) << " | " << pct(m.error.channel[1]) << " | " << pct(m.error.channel[2]) << " | "
               << pct(m.error.display) << " | " << pct(m.error.noise[1]) << " | " << fmt("%.1f", m.ms) << " |\n";
        }
        md << "\n";
    }

    // Summary per configuration: mean over scenes.
    md << "## Summary: what each preset costs and is worth\n\n| configuration | mean R | mean V | mean B | mean display | worst display | mean ms/frame |\n|---|---|---|---|---|---|---|\n";
    std::vector<std::pair<std::string, std::pair<double, double>>> points, sweep;
    for (std::size_t ci = 0; ci < configs.size(); ++ci) {
        double c[3] = {}, d = 0, worst = 0, ms = 0;
        for (std::size_t si = 0; si < specs.size(); ++si) {
            const Measurement& m = results[si][ci];
            for (int k = 0; k < 3; ++k) c[k] += m.error.channel[k] / double(specs.size());
            d += m.error.display / double(specs.size());
            worst = std::max(worst, m.error.display);
            ms += m.ms / double(specs.size());
        }
        md << "| " << configs[ci].name << " | " << pct(c[0]) << " | " << pct(c[1]) << " | " << pct(c[2]) << " | " << pct(d)
           << " | " << pct(worst) << " | " << fmt("%.1f", ms) << " |\n";
        (configs[ci].preset ? points : sweep).push_back({configs[ci].name, {ms, d}});
    }
    md << "\n![error against time per frame](" << "accuracy-plot.svg" << ")\n\n";

    // What the presets cost and are worth, from this run's means (the lead decides the names).
    auto meanOf = [&](std::size_t ci, bool time) {
        double v = 0;
        for (std::size_t si = 0; si < specs.size(); ++si)
            v += (time ? results[si][ci].ms : results[si][ci].error.display) / double(specs.size());
        return v;
    };
    md << "### What each preset costs and is worth\n\n"
       << "From this run (mean display error, mean CPU time relative to draft). `dustdome render` renders "
          "every preset with the automatic multires levels (never more than the preset's): for final that is "
          "the row \"final, auto levels\"; draft has none to lower and preview's one level is kept or dropped "
          "by the same rule.\n\n"
       << "| preset | step (voxels) | multires levels | display error | time |\n|---|---|---|---|---|\n";
    const double draftMs = std::max(meanOf(0, true), 1e-9);
    const scene::QualityPreset presets[] = {scene::QualityPreset::Draft, scene::QualityPreset::Preview,
                                            scene::QualityPreset::Final};
    for (std::size_t ci = 0; ci < 3; ++ci) {
        const render::MarchSettings m = render::presetSettings(presets[ci]);
        md << "| " << configs[ci].name << " | " << fmt("%g", m.stepVoxels) << " | " << m.multiresLevels << " (fixed) | "
           << pct(meanOf(ci, false)) << " | " << fmt("%.1fx", meanOf(ci, true) / draftMs) << " |\n";
    }
    md << "| final, auto levels | " << fmt("%g", render::presetSettings(scene::QualityPreset::Final).stepVoxels)
       << " | automatic, at most 3 | " << pct(meanOf(autoIndex, false)) << " | "
       << fmt("%.1fx", meanOf(autoIndex, true) / draftMs) << " |\n\n"
       << "Fixed 3 levels over-brighten wherever the camera is near a star (inside "
          "scenes): see the per-scene tables. Errors of 10-30% that remain at every setting are the model's "
          "(the voxel table's sphere approximation, the pyramid's averaging, the star's 3/R² voxel), not the "
          "march's: step and termination change them by a point or two.\n\n";

    md << "## Automatic multires levels\n\n"
       << "`render::autoMarchSettings` (core/render/include/dustdome/render/auto_quality.h) keeps multires level i only "
          "where the level's weighted voxel scattering depth in the bluest channel (Σ τ²/Σ τ over the voxels) reaches "
       << render::k_multiresDepthThreshold
       << ": below it the voxel table is linear in τ, a coarse voxel scatters what its fine voxels do, and the level "
          "adds only rectified resampling differences; and only while the camera is at least "
       << render::k_multiresStarClearance
       << " of the level's voxel edges from every star: closer, the level spreads the star's flux over voxels as large as "
          "the camera's distance to it, the spurious brightening paper 000 section 4.2 warns of (the inside scenes show "
          "it at every density). The row \"final, auto levels\" above is the result; per scene:\n\n"
       << depthTable.str() << "\n";

    md << "## Notes\n\n"
       << "- Reading the errors: the per-channel relative RMS is dominated by the brightest pixels (forward-scattered "
          "light next to the star in the inside views), where the reference's own noise is largest too (the 1/r² of a "
          "point source); the display error weighs the whole frame as a viewer sees it. An error close to the noise "
          "column is not resolved: subtract in quadrature for an estimate of the model error alone.\n"
       << "- Times are the CPU renderer's; the GPU path computes the same images (docs/rendering.md) and its time per "
          "frame is in docs/performance.md. The ratios between presets are what carries over.\n"
       << "- The star clearance of the automatic levels was calibrated on these scenes only (camera 0.22 pc from the "
          "star: 1.8 level-1 edges kept the level's benefit, 0.9 level-2 edges did not); other geometries may want "
          "another value.\n"
       << "- Sizes: " << gridResolution << "³ grids and " << imageSize << "² images keep the full report under ~15 minutes on "
          "2 shared cores; errors of the step and table terms scale with the voxel size, not the grid's count, so they carry "
          "over to larger grids of the same nebula, while the multires terms depend on the pyramid's depth.\n"
       << "- Report wall time: "
       << fmt("%.0f s", std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count()) << ".\n";

    const std::string text = md.str();
    const std::filesystem::path svgPath = options.svg.empty() ? options.markdown.parent_path() / "accuracy-plot.svg" : options.svg;
    writeFileAtomically(svgPath, svgPlot(points, sweep));
    writeFileAtomically(options.markdown, text);
    return text;
}

}  // namespace dustdome::accuracy
