#include "commands.h"

#include "dustdome/accuracy/gl_path_tracer.h"
#include "dustdome/accuracy/path_tracer.h"
#include "dustdome/accuracy/report.h"
#include "dustdome/accuracy/slab.h"
#include "dustdome/accuracy/sphere.h"
#include "dustdome/farm/bench.h"
#include "dustdome/gl/context.h"
#include "dustdome/optics/extinction.h"
#include "dustdome/optics/scattering_table.h"
#include "dustdome/optics/table_cache.h"
#include "dustdome/render/gpu_renderer.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <optional>
#include <vector>

#include <cstdio>
#include <iostream>

namespace dustdome::tools {

void addAccuracyCommands(CLI::App& app, CLI::App& bench, CommandContext& ctx) {
    CLI::App* accuracy =
        app.add_subcommand("accuracy", "The fast renderer measured against the exact reference");
    accuracy->require_subcommand(1);
    CLI::App* report = accuracy->add_subcommand("report",
                                                "Measure every preset on every scene and write "
                                                "docs/accuracy.md and docs/accuracy-plot.svg");
    auto options = std::make_shared<accuracy::ReportOptions>();
    report->add_option("--out", options->markdown, "The markdown file (the SVG goes beside it)");
    report->add_flag("--quick", options->quick,
                     "The CI gate's sizes: the full scenes against a reference of 64 paths per "
                     "pixel instead of 256 and more per scene to 1% noise in 4x4 blocks");
    report->add_option("--scenes", options->scenes,
                       "Only the scenes whose name matches this regular expression (e.g. 'tau 10 "
                       ".*outside|g 0.95'): a partial report for work on a few scenes, its "
                       "references those of the full run, the gate on their rows only, without "
                       "the slabs, the uniform sphere and the reseed check, and no --write-baseline");
    report->add_option("--check", options->checkBaseline,
                       "Compare with this baseline (accuracy/baseline/quick.json or full.json) and "
                       "exit 1 when an error "
                       "grows beyond the reference's noise (docs/accuracy.md \"The gate\")");
    report->add_option("--write-baseline", options->writeBaseline,
                       "Write this run's errors as the new baseline");
    report->add_option(
        "--seed", options->seed,
        "The reference's seed (a baseline's errors move within the gate's bound with it)");
    report->callback([options, &ctx] {
        options->log = [](const std::string& line) { std::cerr << line << "\n"; };
        const accuracy::ReportResult r = accuracy::writeAccuracyReport(*options);
        std::cout << "wrote " << options->markdown.string() << "\n";
        if (r.checked) std::cout << r.gateSummary;
        if (!r.passed) ctx.exitCode = k_exitError;
    });

    CLI::App* slab = bench.add_subcommand(
        "accuracy-slab", "The reference's slab benchmark (van de Hulst, g = 0.75, tau = 1)");
    auto photons = std::make_shared<std::uint64_t>(1u << 22);
    slab->add_option("--photons", *photons, "Photons");
    slab->callback([photons] {
        const optics::HenyeyGreenstein phase(0.75);
        const accuracy::SlabResult r =
            accuracy::simulateSlab({.opticalDepth = 1.0, .albedo = 1.0, .phase = &phase}, *photons);
        std::printf(
            "R = %.6f +- %.6f (ref 0.078742), T = %.6f +- %.6f (ref 0.553379), %.2f s, %.2f "
            "Mphotons/s\n",
            r.reflected, r.reflectedError, r.transmittedDiffuse, r.transmittedDiffuseError,
            r.seconds, double(r.photons) / r.seconds * 1e-6);
    });

    // Issue 21 item 8: the reference's camera paths on the CPU and ported to the GL, side by side
    // on the accuracy report's scenes (docs/performance.md "The reference on the GL").
    CLI::App* refGl = bench.add_subcommand(
        "reference-gl", "The Monte-Carlo reference on the CPU and its GL compute port, side by side on the "
                        "accuracy report's scenes: paths per second and their agreement");
    struct RefGlOptions {
        int grid = 32, image = 48, paths = 64, repeat = 3;
        std::vector<std::string> scenes{"tau 1 clumpy outside", "tau 1 clumpy inside", "tau 10 clumpy outside"};
    };
    auto ro = std::make_shared<RefGlOptions>();
    refGl->add_option("--grid", ro->grid, "Dust voxels per edge");
    refGl->add_option("--image", ro->image, "Pixels per edge");
    refGl->add_option("--paths", ro->paths, "Paths per pixel and channel");
    refGl->add_option("--repeat", ro->repeat, "Runs per renderer and scene (medians reported)");
    refGl->add_option("--scene", ro->scenes, "Scenes by the report's names");
    refGl->callback([ro] {
        const std::unique_ptr<gl::HeadlessContext> context = gl::HeadlessContext::create();
        // The scenes need a table to be built; the reference does not read it.
        optics::ScatteringTableParams tp;
        tp.albedo = 0.6;
        tp.phase = std::make_shared<optics::HenyeyGreenstein>(0.6);
        tp.photons = 20000;
        tp.grid.tauCount = 200;
        const optics::ScatteringTable table = optics::computeScatteringTable(tp);
        const optics::HenyeyGreenstein phase(0.6);
        std::printf("%d^3 voxels, %d^2 pixels, %d paths per pixel and channel, median of %d; GL: %s\n", ro->grid,
                    ro->image, ro->paths, ro->repeat, context->info().renderer.c_str());
        std::printf("%-24s %9s %9s %12s %12s %7s %8s %9s\n", "scene", "cpu s", "gl s", "cpu Mpath/s", "gl Mpath/s",
                    "gl/cpu", "|z|>4", "sum gl/cpu");
        for (const std::string& name : ro->scenes) {
            std::optional<accuracy::AccuracySceneSpec> spec;
            for (const accuracy::AccuracySceneSpec& sp : accuracy::accuracyScenes())
                if (sp.name() == name) spec = sp;
            if (!spec) throw Error("bench reference-gl: no accuracy scene named '" + name + "'");
            auto sc = accuracy::makeAccuracyScene(*spec, table, ro->grid, ro->image);
            const accuracy::ReferenceSettings rs{.samplesPerPixel = ro->paths, .seed = 7};
            std::vector<double> cpuS, glS;
            accuracy::ReferenceImage cpu, gpu;
            for (int k = 0; k < ro->repeat; ++k) {
                cpu = accuracy::renderReference(sc->scene, phase, sc->view, rs);
                cpuS.push_back(cpu.stats.seconds);
                gpu = accuracy::renderReferenceGl(sc->scene, phase, sc->view, rs);
                glS.push_back(gpu.stats.seconds);
            }
            // Agreement: z per pixel and channel over both standard errors; the summed radiance's
            // ratio (independent estimators of one image).
            std::size_t beyond = 0, values = 0;
            double sumCpu = 0, sumGl = 0;
            for (int y = 0; y < sc->view.height; ++y)
                for (int x = 0; x < sc->view.width; ++x)
                    for (std::size_t c = 0; c < 3; ++c) {
                        const double a = cpu.radiance.at(x, y, c), b = gpu.radiance.at(x, y, c);
                        const double e = std::hypot(double(cpu.standardError.at(x, y, c)), double(gpu.standardError.at(x, y, c)));
                        sumCpu += a;
                        sumGl += b;
                        ++values;
                        if (e > 0 ? std::abs(a - b) > 4.0 * e : a != b) ++beyond;
                    }
            const double mc = farm::median(cpuS), mg = farm::median(glS);
            const double paths = double(cpu.stats.paths);
            std::printf("%-24s %9.3f %9.3f %12.3f %12.3f %7.2f %7.2f%% %9.4f\n", name.c_str(), mc, mg, paths / mc * 1e-6,
                        paths / mg * 1e-6, mc / mg, 100.0 * double(beyond) / double(values), sumGl / sumCpu);
            std::fflush(stdout);
        }
    });

    // Issue 21 item 7: the object-space multiple scattering's cost per preset, voxels and stars.
    CLI::App* msBench = bench.add_subcommand(
        "multiple-scattering", "The object-space multiple scattering's solution time per preset, grid and star count "
                               "(the uniform sphere at tau 1; median of --runs)");
    struct MsBenchOptions {
        std::vector<int> grids{64, 128};
        std::vector<int> stars{1, 5};
        std::vector<std::string> presets{"draft", "preview", "final"};
        int runs = 3;
    };
    auto mo = std::make_shared<MsBenchOptions>();
    msBench->add_option("--grid", mo->grids, "Dust voxels per edge");
    msBench->add_option("--stars", mo->stars, "Star counts");
    msBench->add_option("--preset", mo->presets, "Presets")->check(CLI::IsMember({"draft", "preview", "final"}));
    msBench->add_option("--runs", mo->runs, "Runs per case (the median is reported)");
    msBench->callback([mo] {
        std::printf("%-8s %6s %6s %6s %10s %12s %9s\n", "preset", "dust", "stars", "tally", "photons", "cell steps", "median s");
        for (const std::string& preset : mo->presets)
            for (int grid : mo->grids)
                for (int stars : mo->stars) {
                    const scene::QualityPreset p = preset == "draft" ? scene::QualityPreset::Draft
                                                   : (preset == "preview" ? scene::QualityPreset::Preview : scene::QualityPreset::Final);
                    const accuracy::MultipleScatteringTiming t = accuracy::timeMultipleScattering(grid, stars, p, mo->runs);
                    std::printf("%-8s %5d³ %6d %5d³ %10llu %12llu %9.2f\n", preset.c_str(), grid, stars, t.gridEdge,
                                static_cast<unsigned long long>(t.photons), static_cast<unsigned long long>(t.cellSteps),
                                t.medianSeconds);
                    std::fflush(stdout);
                }
    });

    // Issue 21: the uniform sphere's escaping fraction per preset and multiple-scattering method
    // against the exact one (docs/accuracy.md "Multiple scattering").
    CLI::App* sphere = bench.add_subcommand(
        "sphere", "The uniform dust sphere with a central star: the light escaping after scattering, "
                  "per preset and multiple-scattering method, against an exact Monte-Carlo");
    struct SphereOptions {
        std::vector<double> taus{0.1, 0.5, 1.0, 2.0, 5.0};
        double albedo = 0.6, g = 0.6;
        int grid = 64, image = 256;
        std::vector<std::string> presets{"draft", "preview", "final"};
        std::vector<std::string> methods{"object", "hierarchy"};
        bool cpu = false, single = false;
        std::uint64_t exactPhotons = 1u << 20, photons = 0;
        int msGrid = 0;
    };
    auto so = std::make_shared<SphereOptions>();
    sphere->add_option("--tau", so->taus, "Radial extinction optical depths");
    sphere->add_option("--albedo", so->albedo, "Albedo");
    sphere->add_option("--g", so->g, "Henyey-Greenstein g");
    sphere->add_option("--grid", so->grid, "Voxels per edge of the box [-1, 1]^3 (the sphere's radius is 0.9 pc)");
    sphere->add_option("--image", so->image, "Pixels per edge of the view");
    sphere->add_option("--preset", so->presets, "Presets")->check(CLI::IsMember({"draft", "preview", "final"}));
    sphere->add_option("--method", so->methods, "Multiple scattering methods")->check(CLI::IsMember({"object", "hierarchy"}));
    sphere->add_option("--exact-photons", so->exactPhotons, "Photons of the exact Monte-Carlo per depth and channel");
    sphere->add_flag("--cpu", so->cpu, "Render on the CPU reference instead of the GPU");
    sphere->add_flag("--single", so->single, "Also the single-scattered light alone per preset");
    sphere->add_option("--ms-photons", so->photons, "Photons of the object-space solution (default: the preset's)");
    sphere->add_option("--ms-grid", so->msGrid, "Its tally grid's largest edge (default: the preset's)");
    sphere->callback([so] {
        std::unique_ptr<gl::HeadlessContext> context;
        std::unique_ptr<render::GpuRenderer> gpu;
        if (!so->cpu) {
            context = gl::HeadlessContext::create();
            gpu = std::make_unique<render::GpuRenderer>();
        }
        optics::ScatteringTableCache cache(optics::defaultCacheDirectory());
        optics::ScatteringTableParams tp;  // the scene preparer's table
        tp.albedo = so->albedo;
        tp.phase = std::make_shared<optics::HenyeyGreenstein>(so->g);
        const std::shared_ptr<const optics::ScatteringTable> table = cache.get(tp);
        const optics::HenyeyGreenstein phase(so->g);
        const optics::Rgb k = optics::channelExtinctionRatios(3.1);
        std::printf("a = %g, g = %g, %d^3 voxels, %d^2 pixels, %s\n", so->albedo, so->g, so->grid, so->image,
                    so->cpu ? "CPU" : "GPU");
        std::printf("%-6s %-8s %-9s %-7s %9s %9s %8s %8s %8s %7s %7s\n", "tau", "preset", "method", "levels",
                    "exact V", "got V", "err R", "err V", "err B", "ms s", "render s");
        for (double tau : so->taus) {
            const double kc[3] = {k.r, k.g, k.b};
            double exact[3];
            for (int c = 0; c < 3; ++c)
                exact[c] = accuracy::simulateSphere({.opticalDepth = kc[c] * tau, .albedo = so->albedo, .phase = &phase},
                                                    so->exactPhotons, 11)
                               .escapedScattered;
            std::vector<std::string> methods = so->methods;
            if (so->single) methods.push_back("single");
            for (const std::string& preset : so->presets)
                for (const std::string& method : methods) {
                    accuracy::SphereRenderCase rc;
                    rc.opticalDepth = tau;
                    rc.albedo = so->albedo;
                    rc.g = so->g;
                    rc.grid = so->grid;
                    rc.image = so->image;
                    rc.preset = preset == "draft" ? scene::QualityPreset::Draft
                                                  : (preset == "preview" ? scene::QualityPreset::Preview : scene::QualityPreset::Final);
                    rc.method = method == "hierarchy" ? scene::MultipleScattering::Hierarchy : scene::MultipleScattering::Object;
                    rc.singleOnly = method == "single";
                    rc.photons = so->photons;
                    rc.maxGridEdge = so->msGrid;
                    const accuracy::SphereRenderResult r = accuracy::renderSphereEscape(rc, *table, gpu.get());
                    std::printf("%-6g %-8s %-9s %-7d %9.4f %9.4f %+7.1f%% %+7.1f%% %+7.1f%% %7.2f %7.2f\n", tau, preset.c_str(),
                                method.c_str(), r.multiresLevels, exact[1], r.escaped[1], 100 * (r.escaped[0] / exact[0] - 1),
                                100 * (r.escaped[1] / exact[1] - 1), 100 * (r.escaped[2] / exact[2] - 1), r.multipleSeconds,
                                r.renderSeconds);
                    std::fflush(stdout);
                }
        }
    });
}

}  // namespace dustdome::tools
