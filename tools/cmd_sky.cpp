// dustdome sky convert / bench sky: thin wrappers over core/sky and render/sky_image.h
// (docs/sky.md; figures in docs/performance.md "Sky").
#include "commands.h"

#include "dustdome/base/error.h"
#include "dustdome/fisheye/domemaster.h"
#include "dustdome/fisheye/domemaster_rays.h"
#include "dustdome/gl/buffer.h"
#include "dustdome/gl/context.h"
#include "dustdome/optics/extinction.h"
#include "dustdome/render/gpu_point_images.h"
#include "dustdome/render/sky_image.h"
#include "dustdome/sky/sky.h"
#include "dustdome/volumes/generator.h"
#include "dustdome/volumes/pyramid.h"

#include <algorithm>
#include <cmath>
#include <chrono>
#include <cstdint>
#include <ctime>
#include <cstdio>
#include <fstream>
#include <memory>
#include <numbers>
#include <span>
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
    std::vector<int> counts{40000, 500000};
    int repeat = 3;
    std::string from{sky::k_kstarsCatalogPath};
    // The sky's exposure (docs/sky.md "Exposure"), which sets both the stars' brightness and how far
    // their glare is drawn (render::skyMinRadiance at the display): shows/sky_example.yaml's.
    double skyExposure = 6.0;
    bool fullGlare = false;  // every star's whole 4° glare (minRadiance 0), as before issue 23's cut
    bool gpu = true;         // also the GPU drawing (render::GpuPointImages), in the same run
    bool profile = false;    // the GPU drawing's parts timed (GpuPointImages::setProfiling)
};

double seconds(std::chrono::steady_clock::time_point t) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

// The process's CPU time, all threads (s).
double cpuSeconds() {
    return double(std::clock()) / CLOCKS_PER_SEC;
}

struct Timing {
    double wall = 0.0, cpu = 0.0;  // medians
};

// One run's wall and CPU seconds.
template <class F>
Timing timeOnce(F&& fn) {
    const auto start = std::chrono::steady_clock::now();
    const double c0 = cpuSeconds();
    fn();
    const double cpu = cpuSeconds() - c0;
    return {seconds(start), cpu};
}
double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
}

template <class F>
Timing medianSeconds(int repeat, F&& fn) {
    std::vector<double> wall, cpu;
    for (int i = 0; i < std::max(1, repeat); ++i) {
        const auto start = std::chrono::steady_clock::now();
        const double c0 = cpuSeconds();
        fn();
        cpu.push_back(cpuSeconds() - c0);
        wall.push_back(seconds(start));
    }
    std::sort(wall.begin(), wall.end());
    std::sort(cpu.begin(), cpu.end());
    return {wall[wall.size() / 2], cpu[cpu.size() / 2]};
}

// Stars beyond the catalog's V = 9.0, for counts it does not hold: directions uniform on the
// sphere and magnitudes from whole-sky star counts growing 10^(0.42 ΔV) (about 1.26e5 to V = 9,
// 3.3e5 to V = 10: Allen's Astrophysical Quantities, star counts), so 500,000 reach V ≈ 10.4;
// colours taken from the catalog's stars in turn. Deterministic (a fixed hash per index).
std::vector<sky::SkyPoint> syntheticFaintStars(const std::vector<sky::SkyPoint>& catalog,
                                               double catalogLimit, std::size_t count, double gain) {
    std::vector<sky::SkyPoint> out;
    const double n0 = double(catalog.size());
    auto hash = [](std::uint64_t x) {  // SplitMix64 (Steele et al. 2014)
        x += 0x9e3779b97f4a7c15ull;
        x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
        x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
        return x ^ (x >> 31);
    };
    auto unit = [&](std::uint64_t x) { return double(hash(x) >> 11) * 0x1.0p-53; };
    for (std::size_t i = catalog.size(); i < count; ++i) {
        // The i-th star in brightness: N(< V) = n0 10^(0.42 (V − V0)).
        const double v = catalogLimit + std::log10(double(i + 1) / n0) / 0.42;
        const double z = 2.0 * unit(3 * i) - 1.0, phi = 2.0 * std::numbers::pi * unit(3 * i + 1);
        const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
        const sky::SkyPoint& like = catalog[hash(3 * i + 2) % catalog.size()];
        // The colour of `like`, at this star's flux.
        const double f = gain * sky::fluxFromMagnitude(v) / std::max(1e-300, like.flux.g);
        out.push_back({{r * std::cos(phi), r * std::sin(phi), z},
                       {like.flux.r * f, like.flux.g * f, like.flux.b * f}});
    }
    return out;
}

void runSkyBench(const SkyBenchOptions& o) {
    std::ifstream in(o.from);
    if (!in)
        throw Error(o.from + ": cannot open (kstars-data's catalog: apt-get install kstars-data)");
    const sky::StarCatalog catalog = sky::parseKStarsCatalog(in, o.from, 9.5);
    // The sky of NGC 1999 (docs/sky.md) at the sky's exposure, with a generated nebula of 64³ in a
    // 2 pc box 4 pc above the camera: the stars behind it are marched through its dust. The
    // frame's exposure is 0, so the display shows the frame as it is.
    const double gain = render::skyFluxGain(sky::fluxFromMagnitude(0.0), o.skyExposure, 0.0);
    std::vector<sky::SkyPoint> all = sky::skyPoints(
        catalog, 99.0, gain, 84.104 * std::numbers::pi / 180.0, -6.716 * std::numbers::pi / 180.0);
    const std::size_t most = std::size_t(*std::max_element(o.counts.begin(), o.counts.end()));
    float faintest = 0.0f;  // the file's faintest star (kstars-data's: V = 9.0)
    for (const sky::CatalogStar& c : catalog.stars) faintest = std::max(faintest, c.vMag);
    const std::vector<sky::SkyPoint> faint = syntheticFaintStars(all, faintest, most, gain);
    const std::size_t real = all.size();
    all.insert(all.end(), faint.begin(), faint.end());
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
    std::printf("bench sky: %zu catalog stars to V = 9.5 (%s), %zu synthetic beyond; %d runs, "
                "median; sky.exposure %g, glare %s\n",
                real, o.from.c_str(), faint.size(), o.repeat, o.skyExposure,
                o.fullGlare ? "whole" : "cut where invisible");
    // The GPU drawing's context (llvmpipe here: the same cores), when one can be made.
    std::unique_ptr<gl::HeadlessContext> context;
    std::unique_ptr<render::GpuPointImages> drawer;
    if (o.gpu) {
        try {
            context = gl::HeadlessContext::create();
            drawer = std::make_unique<render::GpuPointImages>();
            drawer->setProfiling(o.profile);
            std::printf("GPU: %s\n", reinterpret_cast<const char*>(glGetString(GL_RENDERER)));
        } catch (const Error& e) {
            std::printf("GPU: none (%s)\n", e.what());
        }
    }
    std::printf("%6s %7s %10s %10s %10s %12s %10s %10s %10s %10s %8s\n", "size", "stars", "sky_s",
                "sky_cpu_s", "march_s", "frame_pass_s", "sky/pass", "gpu_s", "gpu_cpu_s",
                "setup_s", "cpu/gpu");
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
            const Timing pass = medianSeconds(o.repeat, [&] {
                for (int y = 0; y < size; ++y)
                    for (int x = 0; x < size; ++x)
                        for (std::size_t c = 0; c < 3; ++c) frame.at(x, y, c) += 1e-3f;
            });
            const Timing march = medianSeconds(o.repeat, [&] {
                (void)render::distantStarTransmittance(scene, view.camera.position, stars,
                                                       settings);
            });
            const double minRadiance = o.fullGlare ? 0.0 : render::skyMinRadiance(1.0);
            // As the frame pipeline draws the sky: each chunk of images added into the frame.
            auto cpuDrawing = [&] {
                render::distantStarImages(scene, stars, view, settings, minRadiance,
                                          [&](std::span<const render::StarImage> chunk) {
                                              render::addStarImages(chunk, frame);
                                          });
            };
            // The GPU drawing, as the frame pipeline draws a frame on the GPU: the points (the
            // same march), their setup on the CPU, then GpuPointImages into the frame's buffer,
            // waited for (glFinish).
            gl::Buffer buffer;
            if (drawer) {
                buffer = gl::Buffer::ofSize(std::size_t(size) * std::size_t(size) * 4 * sizeof(float), GL_DYNAMIC_COPY);
                const float zero = 0.0f;
                glClearNamedBufferData(buffer.id(), GL_R32F, GL_RED, GL_FLOAT, &zero);
            }
            std::vector<double> setups;
            std::vector<render::GpuPointImageStats> parts;
            auto gpuDrawing = [&] {
                const std::vector<render::PointSource> points =
                    render::distantStarPoints(scene, stars, view, settings, minRadiance);
                drawer->add(view, points, buffer, true);
                glFinish();
                setups.push_back(drawer->stats().setupSeconds);
                parts.push_back(drawer->stats());
            };
            // The two drawings run by turns, so that a machine whose load changes (other users'
            // builds) weighs on both alike; the ratio is the median of each turn's.
            std::vector<double> cpuWall, cpuCpu, gpuWall, gpuCpu, ratios;
            for (int r = 0; r < std::max(1, o.repeat); ++r) {
                const Timing c = timeOnce(cpuDrawing);
                cpuWall.push_back(c.wall);
                cpuCpu.push_back(c.cpu);
                if (!drawer) continue;
                const Timing g = timeOnce(gpuDrawing);
                gpuWall.push_back(g.wall);
                gpuCpu.push_back(g.cpu);
                ratios.push_back(c.wall / g.wall);
            }
            const Timing draw{median(cpuWall), median(cpuCpu)};
            Timing gpu;
            double setup = 0.0, ratio = 0.0;
            if (drawer) {
                gpu = {median(gpuWall), median(gpuCpu)};
                ratio = median(ratios);
                std::sort(setups.begin(), setups.end());
                setup = setups[setups.size() / 2];
                if (o.profile) {
                    auto median = [&](auto&& field) {
                        std::vector<double> v;
                        for (const render::GpuPointImageStats& s : parts) v.push_back(field(s));
                        std::sort(v.begin(), v.end());
                        return v[v.size() / 2];
                    };
                    using S = render::GpuPointImageStats;
                    std::printf("  GPU parts (medians, s): pointSetup %.4f, bins %.4f, upload %.4f, "
                                "ROW_SUMS %.4f, WEIGHTS %.4f, ROW_LOST %.4f, LOST %.4f, DRAW %.4f; "
                                "%zu points, %zu rows, %zu pixels, %zu layers of %zu rows\n",
                                median([](const S& s) { return s.pointSetupSeconds; }),
                                median([](const S& s) { return s.binSeconds; }),
                                median([](const S& s) { return s.uploadSeconds; }),
                                median([](const S& s) { return s.passSeconds[0]; }),
                                median([](const S& s) { return s.passSeconds[1]; }),
                                median([](const S& s) { return s.passSeconds[2]; }),
                                median([](const S& s) { return s.passSeconds[3]; }),
                                median([](const S& s) { return s.passSeconds[4]; }),
                                parts.back().points, parts.back().rows, parts.back().pixels,
                                parts.back().layers, parts.back().drawRows);
                }
            }
            std::printf("%6d %7zu %10.3f %10.3f %10.3f %12.4f %10.1f %10.3f %10.3f %10.3f %8.2f\n",
                        size, stars.size(), draw.wall, draw.cpu, march.wall, pass.wall,
                        draw.wall / pass.wall, gpu.wall, gpu.cpu, setup, ratio);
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
    b->add_option("--stars", options->counts, "Star counts (the brightest of the catalog, then synthetic fainter ones)")
        ->delimiter(',');
    b->add_option("--repeat", options->repeat, "Runs per measurement (the median is printed)")
        ->check(CLI::Range(1, 100));
    b->add_option("--from", options->from, "kstars-data's star catalog")->capture_default_str();
    b->add_option("--sky-exposure", options->skyExposure,
                  "The sky's exposure in stops (docs/sky.md \"Exposure\"): its brightness and "
                  "how far the glare is drawn")
        ->capture_default_str();
    b->add_flag("--full-glare", options->fullGlare,
                "Draw every star's whole 4 degree glare (no cut)");
    b->add_flag("!--no-gpu", options->gpu, "Time the CPU drawing alone (no GPU drawing beside it)");
    b->add_flag("--profile", options->profile,
                "Time the GPU drawing's parts (a wait for the GPU around each pass)");
    b->callback([options] { runSkyBench(*options); });
}

}  // namespace dustdome::tools
