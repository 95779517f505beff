#include "commands.h"

#include "dustdome/base/check.h"
#include "dustdome/base/embedded_file.h"
#include "dustdome/base/error.h"
#include "dustdome/fisheye/domemaster.h"
#include "dustdome/gl/context.h"
#include "dustdome/image/exr.h"
#include "dustdome/image/png.h"
#include "dustdome/render/bench.h"
#include "dustdome/sequence/exposure.h"
#include "dustdome/sequence/frame_renderer.h"
#include "dustdome/sequence/look.h"
#include "dustdome/sequence/sequence.h"
#include "dustdome/timeline/show.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>

namespace dustdome::embedded_shows {
std::span<const EmbeddedFile> embeddedFiles();  // shows/default.yaml (tools/CMakeLists.txt)
}

namespace dustdome::tools {

namespace {

struct StillOptions {
    std::string show;
    std::optional<std::int64_t> frame;  // default: the show's first
    std::optional<double> time;
    std::string view = "dome";
    std::string out;
    std::string png;      // optional display-referred preview
    std::string ocio;     // optional studio config
    std::string quality;  // empty: the show's
    int width = 1024, height = 576;
    int faceSize = 0;  // 0: from the dome size
    int size = 0;      // 0: the show's dome.size
    bool cpu = false, allowCpuFallback = false, exactSource = false, noJitter = false;
    bool reference = false;          // --reference: quality reference
    std::optional<double> noise;     // --noise: quality.noise, per cent
    bool cpuStars = false;  // --cpu-stars: a GPU frame's stars drawn on the CPU (the reference)
    bool meter = false;  // print the metered exposure and where the frame's histogram sits
    bool floatExr = false;  // --float: 32-bit channels, as render's --float
    bool guides = false;    // --guides: on the PNG only
    // --view dome-sim: the seat (docs/rendering-shows.md "Dome-interior simulation")
    std::vector<double> seat{0, 0, 0}, look{0, 35};
    double seatFov = 90;
    std::optional<double> theatreTilt;  // --theatre-tilt: instead of the show's guides.theatre_tilt
};

scene::QualityPreset parseQuality(const std::string& q) {
    if (const auto preset = scene::qualityPresetFromString(q)) return *preset;
    throw Error("--quality must be draft, preview, final or reference (got '" + q + "')");
}

sequence::FrameView parseView(const std::string& v) {
    if (v == "dome") return sequence::FrameView::Dome;
    if (v == "perspective") return sequence::FrameView::Perspective;
    if (v == "cube") return sequence::FrameView::Cube;
    throw Error("--view must be perspective, cube, dome or dome-sim (got '" + v + "')");
}

// still --meter: the meter's readings at the frame's samples and where the frame's nebula sits
// with the exposure chosen.
void printMeter(sequence::ExposureMeter& meter, const timeline::Show& show, const scene::SceneState& state) {
    if (state.camera.metering != scene::Metering::Auto) {
        std::printf("metering: off (camera.metering); exposure %+.2f stops\n", state.camera.exposure);
        return;
    }
    const sequence::MeterReading r = meter.read(state);
    const double e = scene::appliedExposure(state.camera);
    std::printf("metered exposure %+.2f stops (smoothed over %zu samples) %+.2f camera.exposure = %+.2f stops\n",
                state.camera.meteredExposure, sequence::meterSamples(show, state.time.frame).size(),
                state.camera.exposure, e);
    if (r.empty) {
        std::printf("  this frame: no nebula light to meter\n");
        return;
    }
    std::printf("  this frame: key %+.2f stops (log-average luminance %.4g -> %.2f), white %+.2f stops "
                "(99.9th percentile %.4g -> %.4g, shown at %g of full code value); %s limits; nebula on %.1f%% of the dome\n",
                r.keyStops, r.logAverage, sequence::k_meterKey, r.whiteStops, r.bright,
                r.bright * std::exp2(r.whiteStops), sequence::k_meterBrightDisplay,
                r.keyStops <= r.whiteStops ? "the key" : "the white",
                100.0 * r.nebulaFraction);
    std::printf("  with %+.2f stops: log-average %.4g, 99.9th percentile %.4g (scene-linear, exposed)\n", e,
                r.logAverage * std::exp2(e), r.bright * std::exp2(e));
}

// Every view through the frame pipeline (sequence::FrameRenderer), so that a still and a frame
// of `dustdome render` are the same image.
void runStill(const StillOptions& o) {
    const timeline::Show show = timeline::Show::load(o.show);
    // Only the show's frames, as render and eval take them (issue 20: `still --frame 9999`
    // rendered with exit 0); a time is taken at its nearest frame.
    if (o.time && !std::isfinite(*o.time))
        throw Error("--time must be a finite number of seconds (got " + std::to_string(*o.time) + ")");
    scene::SceneState state =
        o.time ? show.evaluateTime(*o.time) : show.evaluateFrame(o.frame.value_or(show.firstFrame()));
    show.requireFrame(state.time.frame);
    if (o.out.empty() && !o.meter) throw Error("still: give --out FILE.exr (or --meter alone to meter the frame)");
    sequence::FrameRendererOptions ro;
    ro.cpuOnly = o.cpu;
    ro.allowCpuFallback = o.allowCpuFallback;
    ro.exactSource = o.exactSource;
    ro.cpuStars = o.cpuStars;
    ro.jitter = !o.noJitter;
    if (!o.ocio.empty()) ro.ocioConfig = o.ocio;
    if (!o.quality.empty()) ro.quality = parseQuality(o.quality);
    if (o.reference) ro.quality = scene::QualityPreset::Reference;
    if (o.noise) state.referenceNoisePercent = *o.noise;
    ro.faceSize = o.faceSize;
    if (o.size > 0) ro.size = o.size;
    const bool domeSim = o.view == "dome-sim";
    if (o.guides && !domeSim && (o.png.empty() || o.view != "dome"))
        throw Error("--guides are drawn on the PNG preview of a domemaster, never on the EXR: "
                    "give --png FILE (and --view dome)");
    if (domeSim && (o.out.empty() || std::filesystem::path(o.out).extension() != ".png" || !o.png.empty()))
        throw Error("--view dome-sim is a picture of the dome from a seat, display-referred: "
                    "give --out FILE.png (and no --png)");
    if (o.theatreTilt) state.guides.theatreTiltDeg = *o.theatreTilt;
    sequence::FrameRenderer renderer(ro);
    sequence::ExposureMeter meter(renderer);
    meter.meter(show, state);
    if (o.meter) printMeter(meter, show, state);
    if (o.out.empty()) return;
    if (domeSim) {
        fisheye::DomeSeat seat;
        seat.position = {o.seat[0], o.seat[1], o.seat[2]};
        seat.azimuthDeg = o.look[0];
        seat.elevationDeg = o.look[1];
        seat.fovDeg = o.seatFov;
        seat.width = o.width;
        seat.height = o.height;
        const image::Image view = sequence::domeSimulation(renderer, state, seat, o.guides);
        image::PngWriteOptions po;
        po.text[sequence::k_stampShow] = state.show.name;
        po.text[sequence::k_stampFrame] = std::to_string(state.time.frame);
        po.text[sequence::k_stampView] = "dome-sim";
        char where[200];
        std::snprintf(where, sizeof where,
                      "seat (%g, %g, %g) dome radii, looking at azimuth %g, elevation %g deg, "
                      "fov %g deg; theatre tilt %g deg",
                      o.seat[0], o.seat[1], o.seat[2], o.look[0], o.look[1], o.seatFov,
                      state.guides.theatreTiltDeg);
        po.text["dustdome:seat"] = where;
        image::writePng(o.out, view, po);
        std::printf("wrote %s (%dx%d, dome-sim from a %dx%d domemaster, frame %lld: %s)\n", o.out.c_str(),
                    view.width, view.height, renderer.width(), renderer.height(),
                    static_cast<long long>(state.time.frame), where);
        return;
    }
    sequence::FrameRequest request;
    request.view = parseView(o.view);
    request.width = o.width;
    request.height = o.height;
    sequence::FrameFiles files;
    files.exr = o.out;
    files.png = o.png;
    files.guides = o.guides;
    // What render writes (issue 20: a still was float while render wrote half): half RGBA
    // unless --float.
    files.exrPixelType = o.floatExr ? image::ExrPixelType::Float : image::ExrPixelType::Half;
    renderer.renderFrame(state, files, nullptr, request);
    const render::MarchSettings& m = renderer.marchSettings();
    std::printf("wrote %s (%dx%d, %s, frame %lld; %s: step %g voxels, %d multires levels, %s)\n",
                o.out.c_str(), renderer.width(), renderer.height(), o.view.c_str(),
                static_cast<long long>(state.time.frame),
                std::string(scene::toString(renderer.quality(state))).c_str(), m.stepVoxels,
                m.multiresLevels, renderer.rendererName().c_str());
}

// The README's main job: the whole embedded default show (shows/default.yaml) as a domemaster
// EXR sequence with PNG previews and a contact sheet, through `dustdome render`'s pipeline.
void runDemo(const std::string& dir, const std::string& quality, int size, const std::string& frames,
             bool cpu, bool allowCpuFallback, CommandContext& ctx) {
    const EmbeddedFile* file = findEmbeddedFile(embedded_shows::embeddedFiles(), "default.yaml");
    DD_CHECK(file != nullptr);
    const timeline::Show show = timeline::Show::parse(file->source, std::string(file->path) + " (embedded)",
                                                      std::filesystem::current_path());
    sequence::RenderOptions o;
    o.output.directory = dir;
    o.output.png = true;
    if (!quality.empty()) o.output.quality = parseQuality(quality);
    if (size > 0) o.output.size = size;  // as render's --size and --frames (issue 20 item 5)
    if (!frames.empty()) o.frames = sequence::parseFrameRanges(frames);
    o.contactSheet = true;
    o.cpu = cpu;
    o.allowCpuFallback = allowCpuFallback;
    sequence::installStopHandlers();
    const sequence::SequenceReport r = sequence::renderSequence(show, o);
    const sequence::FrameTimings m = sequence::medianTimings(r.timings);
    std::printf("wrote %zu frames of '%s' (EXR + PNG) and %s into %s; median %.2f s per frame\n",
                r.rendered.size(), show.info().name.c_str(), r.contactSheet.filename().string().c_str(),
                dir.c_str(), m.total());
    if (r.interrupted) {
        std::fprintf(stderr, "dustdome: interrupted after %zu frames (no partial frame left)\n",
                     r.rendered.size());
        ctx.exitCode = k_exitInterrupted;
    }
}

// `dustdome look`: issue 22 item 6's measures of how shows look on a dome (docs/look.md).
struct LookOptions {
    std::vector<std::string> shows;
    int frames = 8;
    int size = 512;
    std::string quality = "draft";
    double starCore = sequence::k_lookStarCoreDegrees;
    bool cpu = false;
    bool reddening = false;
    std::string reddeningMaps;  // a folder for the E(B−R) maps, or empty
};

void runLook(const LookOptions& o) {
    sequence::FrameRendererOptions ro;
    ro.cpuOnly = o.cpu;
    ro.quality = parseQuality(o.quality);
    ro.size = o.size;
    sequence::FrameRenderer renderer(ro);
    sequence::ExposureMeter meter(renderer);
    const bool reddening = o.reddening || !o.reddeningMaps.empty();
    if (!o.reddeningMaps.empty()) std::filesystem::create_directories(o.reddeningMaps);
    std::printf("%-28s %6s %12s %12s %12s %16s", "show", "frames", ">=5% white", "clipped", "spread", "exposure");
    if (reddening) std::printf(" %12s %12s %14s", "E(B-R)>=0.1", "E(B-R)>=0.3", "E(B-R) median");
    std::printf("\n%-28s %6s %12s %12s %12s %16s", "", "", "(mean)", "(max)", "(mean, dec)", "(min..max)");
    if (reddening) std::printf(" %12s %12s %14s", "(mean)", "(mean)", "(.. p95), mag");
    std::printf("\n");
    for (const std::string& file : o.shows) {
        const timeline::Show show = timeline::Show::load(file);
        const std::int64_t first = show.firstFrame(), count = show.frameCount();
        const int n = int(std::min<std::int64_t>(o.frames, count));
        double bright = 0, clipped = 0, spread = 0, eMin = 1e300, eMax = -1e300;
        double reddened = 0, deep = 0, median = 0, p95 = 0;
        for (int i = 0; i < n; ++i) {
            const std::int64_t f = n == 1 ? first : first + (count - 1) * i / (n - 1);
            scene::SceneState state = show.evaluateFrame(f);
            meter.meter(show, state);
            const image::Image frame = renderer.render(state);
            const image::Image preview = renderer.preview(state, frame);
            fisheye::DomemasterSpec spec{preview.width, state.dome.fovDeg, state.dome.tiltDeg};
            const std::vector<glm::dvec3> stars = sequence::starDomeDirections(state, spec);
            const sequence::LookMetrics m = sequence::measureLook(preview, spec, stars, o.starCore);
            bright += m.brightFraction / n;
            clipped = std::max(clipped, m.clippedFraction);
            spread += m.spreadDecades / n;
            eMin = std::min(eMin, scene::appliedExposure(state.camera));
            eMax = std::max(eMax, scene::appliedExposure(state.camera));
            if (!reddening) continue;
            // The dust alone, as is and optically thin (sequence/look.h measureReddening).
            sequence::FrameRequest dust;
            dust.drawStars = false;
            dust.drawBackground = false;
            scene::SceneState thin = state;
            thin.nebula.dust.densityScale *= sequence::k_lookThinDust;
            const image::Image dense = renderer.render(state, dust);
            const image::Image thinFrame = renderer.render(thin, dust);
            image::Image map;
            const sequence::ReddeningMetrics r = sequence::measureReddening(
                dense, thinFrame, preview, spec, stars, o.starCore, o.reddeningMaps.empty() ? nullptr : &map);
            reddened += r.reddened / n;
            deep += r.deeplyReddened / n;
            median += r.medianExcess / n;
            p95 += r.p95Excess / n;
            if (!o.reddeningMaps.empty()) {
                // Grey: E(B−R) from 0 (black; also what was not measured) to 1 magnitude (white).
                for (float& v : map.pixels) v = std::isnan(v) ? 0.0f : std::clamp(v, 0.0f, 1.0f);
                const std::string name = std::filesystem::path(file).stem().string() + "_" + std::to_string(f) + ".png";
                image::writePng(std::filesystem::path(o.reddeningMaps) / name, map, {.dither = false});
            }
        }
        std::printf("%-28s %6d %11.1f%% %11.3f%% %12.2f %7.2f..%-7.2f",
                    std::filesystem::path(file).filename().string().c_str(), n, 100 * bright, 100 * clipped,
                    spread, eMin, eMax);
        if (reddening) std::printf(" %11.1f%% %11.1f%% %7.2f..%-6.2f", 100 * reddened, 100 * deep, median, p95);
        std::printf("\n");
    }
}

}  // namespace

void addRenderCommands(CLI::App& app, CLI::App& bench, CommandContext& context) {
    auto look = std::make_shared<LookOptions>();
    auto* lk = app.add_subcommand("look", "How shows look on a dome: lit area, clipping and the nebula's brightness spread (docs/look.md)");
    lk->add_option("shows", look->shows, "show files")->required()->check(CLI::ExistingFile);
    lk->add_option("--samples", look->frames, "frames measured per show, evenly spaced (--frames is a frame list in the other commands)")->check(CLI::Range(1, 10000))
        ->capture_default_str();
    lk->add_option("--size", look->size, "domemaster edge in pixels")->check(CLI::Range(16, 8192))->capture_default_str();
    lk->add_option("--quality", look->quality, "draft, preview or final")
        ->check(CLI::IsMember({"draft", "preview", "final"}))->capture_default_str();
    lk->add_option("--star-core", look->starCore, "degrees around each star left out as its core")
        ->check(CLI::Range(0.0, 90.0))->capture_default_str();
    lk->add_flag("--cpu", look->cpu, "render with the CPU reference instead of the GPU");
    lk->add_flag("--reddening", look->reddening,
                 "also measure how much the dust reddens the nebula: E(B-R) against the same frame's dust made optically thin (docs/look.md)");
    lk->add_option("--reddening-maps", look->reddeningMaps,
                   "write each measured frame's E(B-R) as a grey PNG (0 to 1 magnitude) in this folder; implies --reddening");
    lk->callback([look] { runLook(*look); });

    auto still = std::make_shared<StillOptions>();
    auto* s = app.add_subcommand("still", "Render one frame of a show as a perspective image, a cube map or a domemaster");
    s->add_option("show", still->show, "the show file")->required()->check(CLI::ExistingFile);
    auto* stillFrame = s->add_option("--frame", still->frame, "frame number (t = frame / fps; default: the show's first)");
    s->add_option("--time", still->time, "time in seconds instead of a frame (within the show)")->excludes(stillFrame);
    s->add_option("--view", still->view,
                  "perspective, cube (six faces side by side), dome, or dome-sim (the domemaster on "
                  "a virtual tilted dome seen from --seat; --out F.png)")
        ->check(CLI::IsMember({"perspective", "cube", "dome", "dome-sim"}));
    s->add_option("--seat", still->seat,
                  "dome-sim: the seat's position x y z in dome radii (x right, y up, -z front; 0 0 0 "
                  "the dome's centre)")
        ->expected(3);
    s->add_option("--look", still->look,
                  "dome-sim: where the seat looks, azimuth (clockwise from the front) and elevation "
                  "(above the horizontal), degrees (default 0 35)")
        ->expected(2);
    s->add_option("--seat-fov", still->seatFov, "dome-sim: vertical field of view, degrees (default 90)")
        ->check(CLI::Range(1.0, 179.0));
    s->add_option("--theatre-tilt", still->theatreTilt,
                  "the theatre's dome tilt for the guides and dome-sim, degrees (default: the show's "
                  "guides.theatre_tilt)")
        ->check(CLI::Range(0.0, 90.0));
    s->add_option("--out", still->out, "output EXR file (required unless --meter)");
    s->add_flag("--meter", still->meter,
                "print the metered exposure and where the frame's histogram sits (docs/color.md Exposure)");
    s->add_option("--png", still->png, "also write a display-referred PNG preview (OCIO view)");
    s->add_option("--ocio", still->ocio, "a studio's OCIO config instead of $OCIO or the built-in one")
        ->check(CLI::ExistingFile);
    s->add_option("--quality", still->quality, "draft, preview, final or reference (default: the show's)")
        ->check(CLI::IsMember({"draft", "preview", "final", "reference"}));
    s->add_flag("--reference", still->reference,
                "render with the Monte-Carlo path tracer (quality reference: every order of "
                "scattering, on the CPU, slow) down to --noise or the show's quality.noise");
    s->add_option("--noise", still->noise, "with --reference: the noise target in per cent (default: the show's quality.noise, 2)")
        ->check(CLI::Range(0.1, 50.0));
    s->add_option("--width", still->width, "perspective and dome-sim image width")->check(CLI::Range(1, 16384));
    s->add_option("--height", still->height, "perspective and dome-sim image height")->check(CLI::Range(1, 16384));
    s->add_option("--size", still->size, "domemaster edge in pixels (default: the show's dome.size)")
        ->check(CLI::Range(16, 16384));
    s->add_option("--face-size", still->faceSize, "cube face size (default: full resolution for the dome)")
        ->check(CLI::Range(1, 16384));
    s->add_flag("--guides", still->guides,
                "draw the dome guides (spring line, altitude circles, front, compass, camera forward, "
                "sweet spot, safe-action zone) on the PNG preview or the dome-sim view, for review; "
                "never on the EXR");
    s->add_flag("--float", still->floatExr, "32-bit float EXR instead of half (as render's --float)");
    s->add_flag("--cpu", still->cpu, "render with the CPU reference instead of the GPU");
    s->add_flag("--exact-source", still->exactSource,
                "the exact per-sample source instead of the lit volume (docs/rendering.md)");
    s->add_flag("--cpu-stars", still->cpuStars,
                "draw a GPU frame's stars on the CPU (render::pointImage, the reference) instead "
                "of on the GPU (docs/rendering.md \"Stars\")");
    s->add_flag("--no-jitter", still->noJitter,
                "the march's samples at its steps' midpoints instead of shifted by a fixed per-pixel "
                "jitter (docs/rendering.md \"Banding\"; for comparison)");
    s->add_flag("--allow-cpu-fallback", still->allowCpuFallback,
                "render on the CPU when no GPU context can be made (default: an error)");
    s->callback([still] { runStill(*still); });

    auto* demo = app.add_subcommand("demo", "The main job: the embedded default show as an EXR sequence, PNG previews and a contact sheet");
    auto demoDir = std::make_shared<std::string>("out/demo");
    auto demoQuality = std::make_shared<std::string>();
    auto demoCpu = std::make_shared<bool>(false), demoFallback = std::make_shared<bool>(false);
    demo->add_option("--out", *demoDir, "output folder");
    demo->add_option("--quality", *demoQuality, "draft, preview or final (default: the show's)")
        ->check(CLI::IsMember({"draft", "preview", "final"}));
    auto demoSize = std::make_shared<int>(0);
    auto demoFrames = std::make_shared<std::string>();
    demo->add_option("--size", *demoSize, "domemaster edge in pixels (default: the show's dome.size)")
        ->check(CLI::Range(16, 16384));
    demo->add_option("--frames", *demoFrames, "frames to render: N, A-B[:S] or lists, as render's (default: all)");
    demo->add_flag("--cpu", *demoCpu, "render with the CPU reference instead of the GPU");
    demo->add_flag("--allow-cpu-fallback", *demoFallback,
                   "render on the CPU when no GPU context can be made (default: an error)");
    demo->callback([demoDir, demoQuality, demoSize, demoFrames, demoCpu, demoFallback, &context] {
        runDemo(*demoDir, *demoQuality, *demoSize, *demoFrames, *demoCpu, *demoFallback, context);
    });

    auto* b = bench.add_subcommand(
        "render", "The paper's headline table: fps at 512x512 from a 128^3 generated nebula");
    auto options = std::make_shared<render::RenderBenchOptions>();
    b->add_option("--size", options->size, "image width and height in pixels")->check(CLI::Range(8, 8192));
    b->add_option("--resolution", options->resolution, "nebula voxels along each edge")->check(CLI::Range(8, 1024));
    b->add_option("--repetitions", options->repetitions, "timed runs per configuration (median)")->check(CLI::Range(1, 1000));
    b->add_option("--step", options->stepVoxels, "march step in voxels (default: the draft preset's)")
        ->check(CLI::Range(0.01, 100.0));
    b->add_option("--min-transmittance", options->minTransmittance,
                  "ray termination threshold (default: the draft preset's)")->check(CLI::Range(1e-12, 1.0));
    b->add_option("--max-stars", options->maxStars, "leave out the configurations with more stars")
        ->check(CLI::Range(1, 5));
    b->add_flag("--quick", options->quick, "a small smoke run (128x128, 48^3, 2 runs)");
    b->add_option("--shader-root", options->shaderRoot,
                  "read the ray-caster's shaders from this source tree instead of the built-in copies")
        ->check(CLI::ExistingDirectory);
    b->callback([options] {
        const auto ctx = gl::HeadlessContext::create();
        const render::RenderBenchResult r = render::runRenderBench(*options);
        std::fputs(render::formatRenderBench(r).c_str(), stdout);
    });

    auto* bk = bench.add_subcommand("bake", "The lit volume's bake alone, per star count, with and without the "
                                           "object-space multiple scattering");
    auto bakeOptions = std::make_shared<render::BakeBenchOptions>();
    bk->add_option("--resolution", bakeOptions->resolution, "nebula voxels along each edge")->check(CLI::Range(8, 512));
    bk->add_option("--repetitions", bakeOptions->repetitions, "timed bakes per row (median)")->check(CLI::Range(1, 1000));
    bk->add_flag("!--no-multiple", bakeOptions->multiple, "leave out the rows with the object-space multiple scattering");
    bk->add_option("--shader-root", bakeOptions->shaderRoot,
                   "read the bake's shaders from this source tree instead of the built-in copies")
        ->check(CLI::ExistingDirectory);
    bk->callback([bakeOptions] {
        const auto ctx = gl::HeadlessContext::create();
        std::fputs(render::formatBakeBench(render::runBakeBench(*bakeOptions)).c_str(), stdout);
    });

    auto* z = bench.add_subcommand(
        "lit-zones", "The lit volume's error and time against the exact source, by the size of its exact zones");
    auto zoneOptions = std::make_shared<render::LitZoneBenchOptions>();
    z->add_option("--size", zoneOptions->size, "image width and height in pixels")->check(CLI::Range(8, 4096));
    z->add_option("--resolution", zoneOptions->resolution, "nebula voxels along each edge")->check(CLI::Range(8, 512));
    z->add_option("--repetitions", zoneOptions->repetitions, "timed frames per setting (median)")->check(CLI::Range(1, 1000));
    z->add_option("--zones", zoneOptions->zones, "zone sizes to try, in voxel edges")->check(CLI::Range(0.0, 64.0));
    z->callback([zoneOptions] {
        const auto ctx = gl::HeadlessContext::create();
        std::fputs(render::formatLitZoneBench(render::runLitZoneBench(*zoneOptions)).c_str(), stdout);
    });

    auto* p = bench.add_subcommand(
        "presets", "Each quality preset's error against the CPU reference and its time, and each knob's effect");
    auto presetOptions = std::make_shared<render::PresetBenchOptions>();
    p->add_option("--resolution", presetOptions->resolution, "nebula voxels along each edge")->check(CLI::Range(8, 512));
    p->add_option("--error-size", presetOptions->errorSize, "image size of the comparisons")->check(CLI::Range(8, 2048));
    p->add_option("--time-size", presetOptions->timeSize, "image size of the timings")->check(CLI::Range(8, 8192));
    p->add_option("--repetitions", presetOptions->repetitions, "timed runs per setting (median)")->check(CLI::Range(1, 1000));
    p->add_option("--reference-step", presetOptions->referenceStep, "the CPU reference's step in voxels")
        ->check(CLI::Range(0.01, 1.0));
    p->add_flag("--quick", presetOptions->quick, "a small smoke run");
    p->add_option("--shader-root", presetOptions->shaderRoot,
                  "read the ray-caster's shaders from this source tree instead of the built-in copies")
        ->check(CLI::ExistingDirectory);
    p->callback([presetOptions] {
        const auto ctx = gl::HeadlessContext::create();
        const render::PresetBenchResult r = render::runPresetBench(*presetOptions);
        std::fputs(render::formatPresetBench(r).c_str(), stdout);
    });
}

}  // namespace dustdome::tools
