// dustdome reconstruct: the axisymmetric gas and dust of a planetary nebula from two images
// (paper 001; docs/reconstruct.md), and dustdome bench reconstruct. A thin wrapper over
// reconstruct/.
#include "commands.h"

#include "dustdome/image/exr.h"
#include "dustdome/reconstruct/inputs.h"
#include "dustdome/reconstruct/optimizer.h"
#include "dustdome/reconstruct/outputs.h"
#include "dustdome/reconstruct/synthetic.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace dustdome::tools {

namespace {

struct ReconstructOptions {
    std::string gasImage, visibleImage;
    std::string pipeline = "radio";
    std::string jointWith = "radio";
    double frequencyGHz = 0.0;
    std::string out = "reconstruction";
    int levels = 4;
    int size = 128;
    double tv = 0.0, firstTv = reconstruct::ReconstructionSettings{}.firstTvWeight;
    double dustTv = 0.0, dustMass = 0.0,
           dustToGas = reconstruct::ReconstructionSettings{}.dustToGasWeight;
    double dustTemperature = 0.0, dustTemperatureExponent = -0.4, wavelengthMicron = 0.0;
    int iterations = 80;
    double albedo = 0.6, g = 0.6;
    double inclination = -1.0, orientation = -1000.0;
    std::string inclinationFrom =
        reconstruct::ReconstructionSettings{}.inclinationFromVisible ? "visible" : "first";
    std::string gasMask, visibleMask, backgroundMask;
    bool noBackground = false, gridCenter = false, symmetric = false;
    int volumeResolution = 128;
    double parsecsPerUnit = 0.1;
    bool quiet = false;
};

reconstruct::Pipeline parsePipeline(const std::string& p, const std::string& jointWith) {
    if (p == "radio") return reconstruct::Pipeline::Radio;
    if (p == "infrared") return reconstruct::Pipeline::Infrared;
    if (p == "joint") {
        if (jointWith == "radio") return reconstruct::Pipeline::JointRadio;
        if (jointWith == "infrared") return reconstruct::Pipeline::JointInfrared;
        throw Error("--joint-with: '" + jointWith + "' must be radio or infrared");
    }
    throw Error("--pipeline: '" + p + "' must be radio, infrared or joint");
}

// Progress per level and iteration (every evaluation of loss and gradient), one line each.
std::function<void(const reconstruct::ProgressEvent&)> printer(bool quiet) {
    if (quiet) return nullptr;
    return [](const reconstruct::ProgressEvent& e) {
        std::printf("%-22s level %d/%d %4dx%-4d iteration %4d loss %.6e\n", e.stage.c_str(),
                    e.levels - e.level, e.levels, e.width, e.height, e.evaluation, e.loss);
        std::fflush(stdout);
    };
}

void runReconstruct(const ReconstructOptions& o) {
    const reconstruct::Pipeline pipeline = parsePipeline(o.pipeline, o.jointWith);
    const bool radio =
        pipeline == reconstruct::Pipeline::Radio || pipeline == reconstruct::Pipeline::JointRadio;
    if (radio && !(o.frequencyGHz > 0.0))
        throw Error(
            "--frequency-ghz: the radio pipeline needs the radio image's frequency (GHz) for "
            "U' = 6.85e-10 nu U (paper 001 eq. 3)");
    const reconstruct::SkyImage gas = reconstruct::readSkyImage(o.gasImage);
    const reconstruct::SkyImage visible = reconstruct::readSkyImage(o.visibleImage);
    std::unique_ptr<reconstruct::SkyImage> gasMask, visibleMask;
    if (!o.gasMask.empty())
        gasMask = std::make_unique<reconstruct::SkyImage>(reconstruct::readMask(o.gasMask));
    if (!o.visibleMask.empty())
        visibleMask = std::make_unique<reconstruct::SkyImage>(reconstruct::readMask(o.visibleMask));
    std::unique_ptr<reconstruct::SkyImage> backgroundMask;
    if (!o.backgroundMask.empty())
        backgroundMask =
            std::make_unique<reconstruct::SkyImage>(reconstruct::readMask(o.backgroundMask));
    reconstruct::AlignmentOptions align;
    align.size = o.size;
    align.subtractBackground = !o.noBackground;
    align.estimateCenter = !o.gridCenter;
    if (radio) align.radioFrequencyGHz = o.frequencyGHz;
    const reconstruct::AlignedPair pair = reconstruct::alignImages(
        gas, visible, align, gasMask.get(), visibleMask.get(), backgroundMask.get());
    std::printf("aligned on %dx%d (%s), overlap %.1f%%\n", o.size, o.size,
                gas.wcs && visible.wcs ? "WCS" : "same field, no WCS in both",
                100.0 * pair.overlap);
    reconstruct::ReconstructionSettings s;
    s.levels = o.levels;
    s.maxIterations = o.iterations;
    s.tvWeight = o.tv;
    s.firstTvWeight = o.firstTv;
    s.dustTvWeight = o.dustTv;
    s.dustMassWeight = o.dustMass;
    s.dustToGasWeight = o.dustToGas;
    if (o.inclinationFrom != "first" && o.inclinationFrom != "visible")
        throw Error("--inclination-from: '" + o.inclinationFrom + "' must be first or visible");
    s.inclinationFromVisible = o.inclinationFrom == "visible";
    if (o.dustTemperature > 0.0) {
        if (radio)
            throw Error("--dust-temperature: only the infrared pipeline has a dust image to correct");
        if (!(o.wavelengthMicron > 0.0))
            throw Error("--dust-temperature: give the infrared image's wavelength (--wavelength-um)");
        s.dustTemperature = reconstruct::DustTemperature{.wavelengthMicron = o.wavelengthMicron,
                                                         .temperatureK = o.dustTemperature,
                                                         .exponent = o.dustTemperatureExponent};
    }
    s.equatorialSymmetry = o.symmetric;
    s.optics = {.albedo = o.albedo, .g = o.g};
    if (o.inclination >= 0.0) s.inclinationDeg = o.inclination;
    if (o.orientation > -999.0) s.orientationDeg = o.orientation;
    s.progress = printer(o.quiet);
    // The χ² noise as the alignment measured it (with the background mask, if any).
    s.backgroundNoiseFirst = pair.firstBackground.sigma;
    s.backgroundNoiseVisible = pair.visibleBackground.sigma;
    reconstruct::Reconstruction r =
        reconstruct::reconstruct(pair.first, pair.visible, pair.centerX, pair.centerY, pipeline, s);
    r.firstBackground = pair.firstBackground;
    r.visibleBackground = pair.visibleBackground;
    r.backgroundSubtracted = align.subtractBackground;
    r.centerEstimated = align.estimateCenter;
    const std::string report = reconstruct::writeOutputs(
        o.out, r, {.volumeResolution = o.volumeResolution, .parsecsPerUnit = o.parsecsPerUnit});
    std::printf("%s", report.c_str());
    std::printf(
        "wrote %s/{gas_map,dust_map,first_model,visible_model}.exr, nebula.vdb, "
        "nebula_show.yaml, report.txt\n",
        o.out.c_str());
}

struct BenchOptions {
    int size = 128;
    int repeat = 3;
    int levels = 4;
    bool search = true;
    bool inclinationFromVisible = reconstruct::ReconstructionSettings{}.inclinationFromVisible;
};

// End to end on a synthetic 128x128 pair: read, align, reconstruct (with the angle search),
// write the outputs; the pair itself is made beforehand and not timed.
void runBench(const BenchOptions& o) {
    namespace fs = std::filesystem;
    const fs::path dir = fs::temp_directory_path() / "dustdome_bench_reconstruct";
    fs::create_directories(dir);
    const auto pair = reconstruct::synthetic::syntheticPair(o.size, 73.0, 20.0, true);
    const auto write = [&](const reconstruct::ObservedImage& im, const fs::path& f) {
        image::Image img(im.width, im.height, {"Y"});
        for (std::size_t i = 0; i < im.values.size(); ++i) img.pixels[i] = float(im.values[i]);
        image::ExrWriteOptions w;
        w.pixelType = image::ExrPixelType::Float;
        image::writeExr(f, img, w);
    };
    write(pair.first, dir / "radio.exr");
    write(pair.visible, dir / "halpha.exr");
    std::printf(
        "synthetic nebula (reconstruct/synthetic.h) at i = 73, o = 20, %dx%d, %d levels%s\n",
        o.size, o.size, o.levels,
        !o.search                    ? ", angles given"
        : o.inclinationFromVisible ? ", angles searched, inclination from the visible image"
                                   : ", angles searched");
    {
        // Side by side at the finest level (64x128 map), medians of 5: the precomputed ray plan
        // and τ*'s operator (once per stage), one render of the full model, one loss + adjoint
        // gradient with k_e and Φ solved (the visible stage's evaluation) and one of the
        // emission-only image as a sparse matrix (the first image's); a finite-difference
        // gradient would cost one render per map cell (8192).
        const reconstruct::Nebula truth = reconstruct::synthetic::truthNebula(o.size / 2, o.size);
        const reconstruct::ImageGeometry geo{.width = o.size,
                                             .height = o.size,
                                             .pixelSize = 2.0 / o.size,
                                             .centerX = o.size / 2.0,
                                             .centerY = o.size / 2.0,
                                             .inclinationDeg = 73.0,
                                             .orientationDeg = 20.0};
        const std::vector<double> w(pair.visible.values.size(), 1.0);
        const auto median = [](const std::function<void()>& fn) {
            std::vector<double> t;
            for (int i = 0; i < 5; ++i) {
                const auto t0 = std::chrono::steady_clock::now();
                fn();
                t.push_back(
                    std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
            }
            std::sort(t.begin(), t.end());
            return t[2];
        };
        const double planTime = median([&] { reconstruct::RayPlan p(truth, geo); });
        const reconstruct::RayPlan plan(truth, geo);
        const reconstruct::StarDepthOperator depth(truth.gas.nr, truth.gas.nz, 1.0, 1.0,
                                                   reconstruct::MarchOptions{}.stepCells);
        const reconstruct::ProjectionMatrix projection(plan);
        const double render = median([&] {
            reconstruct::renderImage(truth, plan, reconstruct::ModelTerms::Full, &depth);
        });
        const double gradient = median([&] {
            reconstruct::lossAndGradient(truth, plan, reconstruct::ModelTerms::Full,
                                         pair.visible.values, w, &depth,
                                         {.emissionScale = true, .starLuminosity = true});
        });
        const double emission = median(
            [&] { projection.lossAndGradient(truth.gas, 1.0, pair.first.values, w); });
        std::printf(
            "full model at %dx%d, map %dx%d: ray plan %.4f s, render %.4f s, loss + adjoint "
            "gradient (k_e, Phi solved) %.4f s (%.2f renders); emission-only loss + gradient "
            "%.4f s\n",
            o.size, o.size, o.size / 2, o.size, planTime, render, gradient, gradient / render,
            emission);
    }
    std::printf("%-4s %-9s %-9s %-8s %-8s %-8s %-6s\n", "run", "seconds", "evals", "incl", "rms U'",
                "rms A", "");
    std::vector<double> times;
    for (int run = 0; run < std::max(1, o.repeat); ++run) {
        const auto t0 = std::chrono::steady_clock::now();
        const auto a = reconstruct::readSkyImage(dir / "radio.exr");
        const auto b = reconstruct::readSkyImage(dir / "halpha.exr");
        const reconstruct::AlignedPair p =
            reconstruct::alignImages(a, b, {.size = o.size, .radioFrequencyGHz = 5.0});
        reconstruct::ReconstructionSettings s;
        s.levels = o.levels;
        s.inclinationFromVisible = o.inclinationFromVisible;
        if (!o.search) {
            s.inclinationDeg = 73.0;
            s.orientationDeg = 20.0;
        }
        const reconstruct::Reconstruction r = reconstruct::reconstruct(
            p.first, p.visible, p.centerX, p.centerY, reconstruct::Pipeline::Radio, s);
        reconstruct::writeOutputs(dir / "out", r, {.volumeResolution = 128, .parsecsPerUnit = 0.1});
        const double t =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        times.push_back(t);
        std::printf("%-4d %-9.2f %-9d %-8.2f %-8.5f %-8.5f\n", run, t, r.evaluations,
                    r.geometry.inclinationDeg, r.first.rms, r.visible.rms);
        for (const reconstruct::Reconstruction::Phase& ph : r.phases)
            std::printf("       %-20s %6d evaluations %7.2f s\n", ph.name.c_str(), ph.evaluations,
                        ph.seconds);
        std::fflush(stdout);
    }
    std::sort(times.begin(), times.end());
    std::printf("median %.2f s over %zu runs\n", times[times.size() / 2], times.size());
}

}  // namespace

void addReconstructCommands(CLI::App& app, CLI::App& bench, CommandContext&) {
    auto o = std::make_shared<ReconstructOptions>();
    CLI::App* cmd = app.add_subcommand(
        "reconstruct",
        "Reconstruct an axisymmetric planetary nebula's gas and dust from two images "
        "(paper 001; docs/reconstruct.md)");
    cmd->add_option("GAS_IMAGE", o->gasImage, "radio (U, Jy) or infrared image: FITS, EXR or PNG")
        ->required();
    cmd->add_option("VISIBLE_IMAGE", o->visibleImage, "H-alpha image: FITS, EXR or PNG")
        ->required();
    cmd->add_option("--pipeline", o->pipeline, "radio, infrared or joint")->capture_default_str();
    cmd->add_option("--joint-with", o->jointWith,
                    "what GAS_IMAGE is for --pipeline joint: radio or infrared")
        ->capture_default_str();
    cmd->add_option("--frequency-ghz", o->frequencyGHz, "the radio image's frequency (GHz), eq. 3");
    cmd->add_option("--out", o->out, "output folder")->capture_default_str();
    cmd->add_option("--levels", o->levels, "coarse-to-fine levels")->capture_default_str();
    cmd->add_option("--size", o->size, "working grid (pixels per side)")->capture_default_str();
    cmd->add_option("--tv", o->tv, "total-variation weight on the fitted maps (0: none)")
        ->capture_default_str();
    cmd->add_option("--first-tv", o->firstTv,
                    "total-variation weight on the first image's map in the final fit")
        ->capture_default_str();
    cmd->add_option("--dust-tv", o->dustTv,
                    "total-variation weight on the dust fitted to the visible image (0: none)")
        ->capture_default_str();
    cmd->add_option("--dust-mass", o->dustMass,
                    "weight of the least-dust prior on the dust fitted to the visible image")
        ->capture_default_str();
    cmd->add_option("--dust-to-gas", o->dustToGas,
                    "weight of the fitted dust-to-gas ratio prior (dust ~ q gas) on the dust "
                    "fitted to the visible image")
        ->capture_default_str();
    cmd->add_option("--dust-temperature", o->dustTemperature,
                    "infrared: the dust temperature (K) at half the image side from the star, "
                    "T ~ distance^exponent; divides the thermal emission out of the dust map");
    cmd->add_option("--dust-temperature-exponent", o->dustTemperatureExponent,
                    "infrared: the temperature's power of the distance (-2/(4+beta))")
        ->capture_default_str();
    cmd->add_option("--wavelength-um", o->wavelengthMicron,
                    "infrared: the image's wavelength (micron), for --dust-temperature");
    cmd->add_option("--iterations", o->iterations, "L-BFGS-B iterations per stage and level")
        ->capture_default_str();
    cmd->add_option("--albedo", o->albedo, "dust albedo")->capture_default_str();
    cmd->add_option("--g", o->g, "Henyey-Greenstein g")->capture_default_str();
    cmd->add_option("--inclination", o->inclination,
                    "fix the inclination (deg) instead of searching");
    cmd->add_option("--inclination-from", o->inclinationFrom,
                    "the searched inclination from the first image's profile or the visible "
                    "image's (docs/reconstruct.md \"Angles\")")
        ->capture_default_str();
    cmd->add_option("--orientation", o->orientation,
                    "fix the orientation (deg) instead of searching");
    cmd->add_option("--gas-mask", o->gasMask, "mask for GAS_IMAGE (0: excluded)");
    cmd->add_option("--visible-mask", o->visibleMask, "mask for VISIBLE_IMAGE (0: excluded)");
    cmd->add_option("--background-mask", o->backgroundMask,
                    "sky pixels (> 0) of VISIBLE_IMAGE's grid for the background (default: the "
                    "corners outside the inscribed circle)");
    cmd->add_flag("--symmetric", o->symmetric,
                  "constrain both maps to be symmetric about the equatorial plane");
    cmd->add_flag("--no-background", o->noBackground, "do not subtract the sky background");
    cmd->add_flag("--grid-center", o->gridCenter,
                  "the star at the grid's centre instead of the first image's centroid");
    cmd->add_option("--volume-resolution", o->volumeResolution,
                    "voxels along the volume's longest edge")
        ->capture_default_str();
    cmd->add_option("--pc-per-unit", o->parsecsPerUnit, "parsecs per half image side")
        ->capture_default_str();
    cmd->add_flag("--quiet", o->quiet, "no per-iteration progress");
    cmd->callback([o] { runReconstruct(*o); });

    auto b = std::make_shared<BenchOptions>();
    CLI::App* bc = bench.add_subcommand("reconstruct", "A 128x128 radio + H-alpha pair end to end");
    bc->add_option("--size", b->size, "image size")->capture_default_str();
    bc->add_option("--repeat", b->repeat, "runs (median reported)")->capture_default_str();
    bc->add_option("--levels", b->levels, "coarse-to-fine levels")->capture_default_str();
    bc->add_flag("!--no-search", b->search, "give the angles instead of searching them");
    bc->add_flag("--inclination-from-visible", b->inclinationFromVisible,
                 "search the inclination with the visible image's profile");
    bc->callback([b] { runBench(*b); });
}

}  // namespace dustdome::tools
