// dustdome sky convert / bench sky: thin wrappers over core/sky and render/sky_image.h
// (docs/sky.md; figures in docs/performance.md "Sky").
#include "commands.h"

#include "dustdome/base/error.h"
#include "dustdome/fisheye/domemaster.h"
#include "dustdome/fisheye/domemaster_rays.h"
#include "dustdome/optics/extinction.h"
#include "dustdome/render/sky_image.h"
#include "dustdome/sky/sky.h"
#include "dustdome/volumes/generator.h"
#include "dustdome/volumes/pyramid.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <memory>
#include <numbers>
#include <string>
#include <vector>

namespace dustdome::tools {

namespace {

struct ConvertOptions {
    std::string from{sky::k_kstarsCatalogPath};
    std::string out;
    double magnitudeLimit = 8.0;
};

void runConvert(const ConvertOptions& o) {
    std::ifstream in(o.from);
    if (!in)
        throw Error(o.from + ": cannot open (kstars-data's catalog: apt-get install kstars-data)");
    const sky::StarCatalog c = sky::parseKStarsCatalog(in, o.from, o.magnitudeLimit);
    c.write(o.out);
    std::printf("%zu stars to V = %g from %s in %s (%zu bytes)\n", c.stars.size(), o.magnitudeLimit,
                o.from.c_str(), o.out.c_str(), c.toBytes().size());
}

struct SkyBenchOptions {
    std::vector<int> sizes{1024, 2048, 4096};
    std::vector<int> counts{9000, 40000};
    int repeat = 3;
    std::string from{sky::k_kstarsCatalogPath};
    // The frame's exposure times the sky's gain, in stops, that sets where the glare is cut
    // (render::skyMinRadiance): shows/sky_example.yaml's exposure 1 and gain −9.
    double stops = -8.0;
    bool fullGlare =
        false;  // every star's whole 4° glare (minRadiance 0), as before issue 23's cut
};

double seconds(std::chrono::steady_clock::time_point t) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

template <class F>
double medianSeconds(int repeat, F&& fn) {
    std::vector<double> t;
    for (int i = 0; i < std::max(1, repeat); ++i) {
        const auto start = std::chrono::steady_clock::now();
        fn();
        t.push_back(seconds(start));
    }
    std::sort(t.begin(), t.end());
    return t[t.size() / 2];
}

void runSkyBench(const SkyBenchOptions& o) {
    std::ifstream in(o.from);
    if (!in)
        throw Error(o.from + ": cannot open (kstars-data's catalog: apt-get install kstars-data)");
    const sky::StarCatalog catalog = sky::parseKStarsCatalog(in, o.from, 9.5);
    // The sky of NGC 1999 (docs/sky.md) with a generated nebula of 64³ in a 2 pc box 4 pc above
    // the camera: the stars behind it are marched through its dust.
    const std::vector<sky::SkyPoint> all = sky::skyPoints(
        catalog, 99.0, 0.0, 84.104 * std::numbers::pi / 180.0, -6.716 * std::numbers::pi / 180.0);
    const volumes::MemoryBudget budget = volumes::MemoryBudget::system();
    scene::DustGeneratorRecipe recipe;
    recipe.resolution = 64;
    const volumes::Box box{{-1, 3, -1}, {2, 2, 2}};
    const volumes::DustPyramid pyramid(volumes::generateNebula(recipe, box, 10.0, budget), 1,
                                       budget);
    render::RenderScene scene;
    scene.dust = &pyramid;
    scene.optics.albedo = 0.6;
    scene.optics.extinctionRatio = optics::channelExtinctionRatios(3.1);
    std::printf("bench sky: %zu catalog stars to V = 9.5 (%s); %d runs, median; glare %s\n",
                all.size(), o.from.c_str(), o.repeat,
                o.fullGlare ? "whole" : ("cut at " + std::to_string(o.stops) + " stops").c_str());
    std::printf("%6s %7s %12s %12s %12s %10s\n", "size", "stars", "sky_s", "march_s",
                "frame_pass_s", "sky/pass");
    for (int count : o.counts) {
        std::vector<render::DistantStar> stars;
        for (std::size_t i = 0; i < std::min(all.size(), std::size_t(count)); ++i)
            stars.push_back({all[i].direction, all[i].flux});
        for (int size : o.sizes) {
            fisheye::DomemasterSpec spec;
            spec.size = size;
            const render::View view = fisheye::domemasterView(render::RenderCamera{}, spec);
            const render::MarchSettings settings;
            image::Image frame(size, size, {"R", "G", "B"});
            // The baseline: one pass that adds to every pixel of the frame.
            const double pass = medianSeconds(o.repeat, [&] {
                for (int y = 0; y < size; ++y)
                    for (int x = 0; x < size; ++x)
                        for (std::size_t c = 0; c < 3; ++c) frame.at(x, y, c) += 1e-3f;
            });
            const double march = medianSeconds(o.repeat, [&] {
                (void)render::distantStarTransmittance(scene, view.camera.position, stars,
                                                       settings);
            });
            const double minRadiance =
                o.fullGlare ? 0.0 : render::skyMinRadiance(std::exp2(o.stops));
            const double draw = medianSeconds(o.repeat, [&] {
                const render::StarImage img =
                    render::distantStarImage(scene, stars, view, settings, minRadiance);
                render::addStarImages({img}, frame);
            });
            std::printf("%6d %7zu %12.3f %12.3f %12.4f %10.1f\n", size, stars.size(), draw, march,
                        pass, draw / pass);
            std::fflush(stdout);
        }
    }
}

}  // namespace

void addSkyCommands(CLI::App& app, CLI::App& bench, CommandContext&) {
    auto* skyCmd = app.add_subcommand("sky", "The real sky's star catalog (docs/sky.md)");
    skyCmd->require_subcommand(1);
    auto convert = std::make_shared<ConvertOptions>();
    auto* c = skyCmd->add_subcommand(
        "convert", "Convert kstars-data's stars.dat into a dustdome star catalog");
    c->add_option("--from", convert->from, "kstars-data's star catalog")->capture_default_str();
    c->add_option("-o,--output", convert->out, "The catalog file to write (.ddstars)")->required();
    c->add_option("--magnitude-limit", convert->magnitudeLimit, "Faintest V magnitude kept")
        ->capture_default_str()
        ->check(CLI::Range(-2.0, 20.0));
    c->callback([convert] { runConvert(*convert); });

    auto options = std::make_shared<SkyBenchOptions>();
    auto* b = bench.add_subcommand(
        "sky", "Catalog stars drawn on a domemaster through the dust, by size and count");
    b->add_option("--sizes", options->sizes, "Domemaster sizes in pixels")->delimiter(',');
    b->add_option("--stars", options->counts, "Star counts (the brightest of the catalog)")
        ->delimiter(',');
    b->add_option("--repeat", options->repeat, "Runs per measurement (the median is printed)")
        ->check(CLI::Range(1, 100));
    b->add_option("--from", options->from, "kstars-data's star catalog")->capture_default_str();
    b->add_option(
         "--stops", options->stops,
         "Exposure plus sky gain in stops, for where the glare is cut (render::skyMinRadiance)")
        ->capture_default_str();
    b->add_flag("--full-glare", options->fullGlare,
                "Draw every star's whole 4 degree glare (no cut)");
    b->callback([options] { runSkyBench(*options); });
}

}  // namespace dustdome::tools
