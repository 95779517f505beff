#include "dustdome/preview/bench.h"

#include "dustdome/color/config.h"
#include "dustdome/preview/display.h"
#include "dustdome/fisheye/domemaster.h"
#include "dustdome/sequence/frame_renderer.h"
#include "dustdome/timeline/show.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <vector>

namespace dustdome::preview {

namespace {
double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    const std::size_t n = v.size();
    return n == 0 ? 0.0 : n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}
using Clock = std::chrono::steady_clock;
double ms(Clock::time_point a, Clock::time_point b) {
    return std::chrono::duration<double, std::milli>(b - a).count();
}
}  // namespace

PreviewBenchResult runPreviewBench(const PreviewBenchOptions& o) {
    const timeline::Show show = timeline::Show::load(o.show);
    scene::QualityPreset preset = scene::QualityPreset::Draft;
    if (o.quality == "preview")
        preset = scene::QualityPreset::Preview;
    else if (o.quality == "final")
        preset = scene::QualityPreset::Final;
    // The window's frame pipeline (app.cpp), in this context.
    sequence::FrameRendererOptions ro;
    ro.useCurrentContext = true;
    ro.quality = preset;
    ro.size = o.size;
    ro.domePath = o.direct ? sequence::DomePath::Direct : sequence::DomePath::CubeFaces;
    sequence::FrameRenderer renderer(ro);
    const gl::ShaderLibrary library = previewShaderLibrary();
    const DisplayPass display(library, color::ColorConfig::select(), {});

    // The window's framebuffer, offscreen: 8-bit RGBA as GLFW's default.
    GLuint target = 0, fbo = 0;
    glCreateTextures(GL_TEXTURE_2D, 1, &target);
    glTextureStorage2D(target, 1, GL_RGBA8, o.size, o.size);
    glCreateFramebuffers(1, &fbo);
    glNamedFramebufferTexture(fbo, GL_COLOR_ATTACHMENT0, target, 0);
    glBindFramebuffer(GL_FRAMEBUFFER, fbo);

    PreviewBenchResult r;
    r.renderer = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
    struct Times {
        std::vector<double> frame, prepare, dome, display;
    };
    std::array<Times, k_coarsestLevel + 1> times;
    // The window's frame (app.cpp renderFrame, then the display pass), phase by phase.
    const auto frameTime = [&](std::int64_t frame, int level) {
        const auto t0 = Clock::now();
        const scene::SceneState s = show.evaluateFrame(frame);
        sequence::FrameRequest request;
        request.coarseLevel = level;
        sequence::FrameTimings t;
        renderer.renderInPlace(s, request, &t);
        glFinish();
        const auto t2 = Clock::now();
        const fisheye::DomemasterSpec dome{o.size, s.dome.fovDeg, s.dome.tiltDeg};
        r.levels[std::size_t(level)].faceSize = std::max(16, fisheye::fullResolutionFaceSize(dome) >> level);
        r.levels[std::size_t(level)].stepVoxels = renderer.marchSettings().stepVoxels;
        display.draw(renderer.texture(), 0, 0, o.size, o.size, scene::appliedExposure(s.camera));
        glFinish();
        const auto t3 = Clock::now();
        Times& tm = times[std::size_t(level)];
        tm.frame.push_back(ms(t0, t3));
        tm.prepare.push_back(1e3 * t.prepare);
        tm.dome.push_back(ms(t0, t2) - 1e3 * t.prepare);
        tm.display.push_back(ms(t2, t3));
    };
    // The window's refinement (app.cpp iterate): tiles for about the budget, then the display
    // pass, per loop iteration, until the refined frame is complete.
    std::vector<double> refineFrames, iterations;
    const auto refineTime = [&](std::int64_t frame) {
        const scene::SceneState s = show.evaluateFrame(frame);
        const auto t0 = Clock::now();
        sequence::FrameRequest request;
        request.tileSize = o.tileSize;
        renderer.begin(s, request);
        r.refine.tiles = renderer.tileCount();
        bool done = false;
        auto shown = t0;
        while (!done) {
            const auto i0 = Clock::now();
            done = renderer.refine(o.refineBudgetSeconds);
            // As the window: the progress is shown four times a second, the frame when done.
            if (done || ms(shown, i0) > 250.0) {
                display.draw(renderer.texture(), 0, 0, o.size, o.size, scene::appliedExposure(s.camera));
                shown = i0;
            }
            glFinish();
            const double t = ms(i0, Clock::now());
            iterations.push_back(t);
            r.refine.worstIterationMs = std::max(r.refine.worstIterationMs, t);
        }
        refineFrames.push_back(ms(t0, Clock::now()));
    };
    if (o.direct) {
        // The direct path's difference from the batch path, on the first frame's refined render.
        const scene::SceneState s = show.evaluateFrame(show.firstFrame());
        // Without the stars: their footprints are drawn on the faces or in the fisheye, at
        // different pixel scales, and their peaks would dominate the sum.
        sequence::FrameRequest dustOnly;
        dustOnly.drawStars = false;
        sequence::FrameRendererOptions co = ro;
        co.domePath = sequence::DomePath::CubeFaces;
        const image::Image cube = sequence::FrameRenderer(co).render(s, dustOnly);
        const image::Image direct = renderer.render(s, dustOnly);
        double diff2 = 0, ref2 = 0;
        for (std::size_t i = 0; i < cube.pixels.size() / 4; ++i) {
            if (cube.pixels[4 * i + 3] < 1.0f || direct.pixels[4 * i + 3] < 1.0f) continue;
            for (std::size_t c = 0; c < 3; ++c) {
                const double d = double(direct.pixels[4 * i + c]) - double(cube.pixels[4 * i + c]);
                diff2 += d * d;
                ref2 += double(cube.pixels[4 * i + c]) * double(cube.pixels[4 * i + c]);
            }
        }
        r.directVsCubeRms = ref2 > 0 ? std::sqrt(diff2 / ref2) : 0.0;
    }
    frameTime(show.firstFrame(), 0);  // warm-up: volumes, tables, shader compiles
    times = {};
    const std::int64_t span = std::max<std::int64_t>(1, show.frameCount());
    for (int rep = 0; rep < o.repetitions; ++rep)
        for (int i = 0; i < o.frames; ++i) {
            const std::int64_t f =
                show.firstFrame() + (std::int64_t(i) * span / std::max(1, o.frames)) % span;
            for (int level = 0; level <= k_coarsestLevel; ++level) frameTime(f, level);
            refineTime(f);
        }
    r.refine.frameMs = median(refineFrames);
    r.refine.iterations = iterations.size();
    r.refine.iterationMs = median(iterations);
    if (!iterations.empty()) {
        std::sort(iterations.begin(), iterations.end());
        r.refine.p95IterationMs = iterations[std::min(
            iterations.size() - 1, std::size_t(0.95 * double(iterations.size() - 1) + 0.5))];
    }
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    glDeleteFramebuffers(1, &fbo);
    glDeleteTextures(1, &target);
    for (std::size_t l = 0; l < times.size(); ++l) {
        PreviewBenchLevel& L = r.levels[l];
        L.frameMs = median(times[l].frame);
        L.prepareMs = median(times[l].prepare);
        L.domeMs = median(times[l].dome);
        L.displayMs = median(times[l].display);
        L.fps = L.frameMs > 0 ? 1e3 / L.frameMs : 0.0;
    }
    return r;
}

std::string formatPreviewBench(const PreviewBenchOptions& o, const PreviewBenchResult& r) {
    std::string out = "preview of " + o.show.string() + ", " + std::to_string(o.size) +
                      "^2 domemaster, " + o.quality + " quality, " + r.renderer +
                      ", medians over " + std::to_string(o.frames * o.repetitions) + " frames\n";
    if (o.direct) {
        char line[200];
        std::snprintf(line, sizeof line,
                      "dome path: direct fisheye ray-casting (faces: the equivalent cube-face size); "
                      "refined frame vs the cube-face path (stars left out): %.2f%% relative RMS\n",
                      100.0 * r.directVsCubeRms);
        out += line;
    }
    out +=
        "| level | faces | step (voxels) | fps | frame ms | prepare ms | faces + fisheye ms | "
        "display ms |\n";
    out += "|---|---|---|---|---|---|---|---|\n";
    char buf[256];
    for (std::size_t l = 0; l < r.levels.size(); ++l) {
        const PreviewBenchLevel& L = r.levels[l];
        std::snprintf(buf, sizeof buf, "| %s | %d^2 | %g | %.2f | %.0f | %.1f | %.0f | %.1f |\n",
                      l == 0 ? "0 (refined)" : std::to_string(l).c_str(), L.faceSize, L.stepVoxels,
                      L.fps, L.frameMs, L.prepareMs, L.domeMs, L.displayMs);
        out += buf;
    }
    std::snprintf(buf, sizeof buf,
                  "refined frame in %d tiles of %d^2 (budget %.0f ms per loop iteration): "
                  "%.0f ms to the refined frame (median); %zu loop iterations: %.1f ms median, "
                  "%.1f ms 95th percentile, %.1f ms longest (the worst wait of an input)\n",
                  r.refine.tiles, o.tileSize, o.refineBudgetSeconds * 1e3, r.refine.frameMs,
                  r.refine.iterations, r.refine.iterationMs, r.refine.p95IterationMs,
                  r.refine.worstIterationMs);
    out += buf;
    return out;
}

}  // namespace dustdome::preview
