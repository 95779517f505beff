#include "dustdome/sequence/frame_bench.h"

#include "dustdome/base/error.h"
#include "dustdome/fisheye/domemaster_rays.h"
#include "dustdome/optics/table_cache.h"
#include "dustdome/render/scene_preparer.h"
#include "dustdome/render/star_image.h"
#include "dustdome/sequence/sequence.h"
#include "dustdome/timeline/show.h"

#include <glm/geometric.hpp>
#include <glm/matrix.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <system_error>

namespace dustdome::sequence {
namespace fs = std::filesystem;

FrameBenchResult runFrameBench(const timeline::Show& show, const FrameBenchOptions& o) {
    if (o.repetitions < 1) throw Error("--repetitions must be at least 1");
    const fs::path scratch = o.scratch.empty() ? fs::temp_directory_path() / "dustdome-bench-frame" : o.scratch;
    fs::create_directories(scratch);
    FrameBenchResult result;
    FrameRendererOptions ro;
    ro.cpuOnly = o.cpu;
    const std::vector<bool> sources = o.compareSources ? std::vector<bool>{false, true} : std::vector<bool>{false};
    const std::vector<bool> starPaths = o.compareStars ? std::vector<bool>{false, true} : std::vector<bool>{false};
    for (int size : o.sizes) {
        for (scene::QualityPreset preset : o.presets)
        for (const bool exact : sources)
        for (const bool cpuStars : starPaths) {
            ro.size = size;
            ro.quality = preset;
            ro.exactSource = exact;
            ro.cpuStars = cpuStars;
            FrameRenderer renderer(ro);  // one per configuration: quality and size are fixed per renderer
            result.device = renderer.usesGpu() ? "GPU ray-caster and resampler" : "CPU reference";
            scene::SceneState state;
            FrameFiles files;
            files.exr = scratch / "frame.exr";
            show.evaluateFrame(o.frame, state);
            renderer.renderFrame(state, files);  // warm-up: volumes, depths, tables, shaders
            std::vector<FrameTimings> t;
            std::vector<double> totals;
            for (int r = 0; r < o.repetitions; ++r) {
                show.evaluateFrame(std::min(o.frame + 1 + r, show.lastFrame()), state);
                t.push_back(renderer.renderFrame(state, files));
                totals.push_back(t.back().total());
            }
            std::sort(totals.begin(), totals.end());
            const std::size_t n = totals.size();
            FrameBenchRow row{size, preset, exact, cpuStars, medianTimings(t),
                              n % 2 ? totals[n / 2] : 0.5 * (totals[n / 2 - 1] + totals[n / 2])};
            std::fprintf(stderr, "bench frame: %d px %s%s%s: %.3f s\n", size,
                         std::string(scene::toString(preset)).c_str(), exact ? " (exact source)" : "",
                         cpuStars ? " (stars on the CPU)" : "", row.medianTotal);
            result.rows.push_back(row);
        }
    }
    std::error_code ec;
    fs::remove_all(scratch, ec);
    return result;
}

namespace {
// Whether the run compared the two drawings of the stars (a row with cpuStars).
bool comparesStars(const FrameBenchResult& r) {
    for (const FrameBenchRow& row : r.rows)
        if (row.cpuStars) return true;
    return false;
}
}  // namespace

std::string formatFrameBench(const FrameBenchResult& r) {
    std::string out = "Device: " + r.device + "\n\n";
    out += "| size | preset | source | stars | prepare s | ray-casting s | resampling s | color s | EXR writing s | total s | speed-up |\n";
    out += "|---:|---|---|---|---:|---:|---:|---:|---:|---:|---:|\n";
    char buf[320];
    for (std::size_t i = 0; i < r.rows.size(); ++i) {
        const FrameBenchRow& row = r.rows[i];
        // The lit volume's row against the exact source's of the same configuration, when both
        // ran; with --compare-stars, the GPU's drawing of the stars against the CPU's.
        char speedup[32] = "";
        for (std::size_t j = i + 1; j < r.rows.size() && row.medianTotal > 0; ++j) {
            const FrameBenchRow& other = r.rows[j];
            if (other.size != row.size || other.preset != row.preset) break;
            const bool pair = comparesStars(r) ? (!row.cpuStars && other.cpuStars && other.exactSource == row.exactSource)
                                                : (!row.exactSource && other.exactSource);
            if (pair) {
                std::snprintf(speedup, sizeof speedup, "%.2fx", other.medianTotal / row.medianTotal);
                break;
            }
        }
        std::snprintf(buf, sizeof buf, "| %d | %s | %s | %s | %.3f | %.3f | %.3f | %.3f | %.3f | %.3f | %s |\n",
                      row.size, std::string(scene::toString(row.preset)).c_str(),
                      row.exactSource ? "exact" : "lit volume", row.cpuStars ? "CPU" : "GPU", row.median.prepare,
                      row.median.rayCasting, row.median.resampling, row.median.color,
                      row.median.writing, row.medianTotal, speedup);
        out += buf;
    }
    return out;
}

namespace {
double medianOf(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    const std::size_t n = v.size();
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}
double secondsSince(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}
}  // namespace

StarBenchResult runStarBench(const timeline::Show& show, const StarBenchOptions& o) {
    if (o.repetitions < 1) throw Error("--repetitions must be at least 1");
    const scene::SceneState state = show.evaluateFrame(o.frame);
    if (state.stars.empty()) throw Error("bench stars: the show has no star to copy");
    optics::ScatteringTableCache cache(optics::defaultCacheDirectory());
    render::ScenePreparer preparer(cache);
    render::RenderScene scene = preparer.prepare(state);
    const render::RenderStar first = scene.stars.front();
    const render::RenderCamera camera = render::renderCamera(state.camera);
    const double distance = std::max(1e-3, glm::length(first.position - camera.position));
    StarBenchResult result;
    for (const int size : o.sizes) {
        const fisheye::DomemasterSpec spec{size, state.dome.fovDeg, state.dome.tiltDeg};
        const render::View view = fisheye::domemasterView(camera, spec);
        const glm::dmat3 cameraFromDome = glm::transpose(fisheye::domeFromCamera(spec));
        image::Image frame(size, size, {"R", "G", "B", "A"});
        std::vector<double> pass;
        for (int r = 0; r < o.repetitions; ++r) {
            const auto t0 = std::chrono::steady_clock::now();
            for (float& v : frame.pixels) v += 1e-6f;
            pass.push_back(secondsSince(t0));
        }
        for (const int count : o.starCounts) {
            // A golden-angle spiral over the dome's upper 80 degrees of elevation.
            scene.stars.clear();
            for (int i = 0; i < count; ++i) {
                const double z = 1.0 - (i + 0.5) / count * std::sin(80.0 * std::numbers::pi / 180.0);
                const double phi = i * std::numbers::pi * (3.0 - std::sqrt(5.0));
                const double s = std::sqrt(std::max(0.0, 1.0 - z * z));
                const glm::dvec3 dome(s * std::cos(phi), z, s * std::sin(phi));
                render::RenderStar star = first;
                star.position = camera.position + distance * (camera.orientation * (cameraFromDome * dome));
                scene.stars.push_back(star);
            }
            std::vector<double> times;
            long long pixels = 0;
            for (int r = 0; r < o.repetitions; ++r) {
                const auto t0 = std::chrono::steady_clock::now();
                const std::vector<render::StarImage> images = render::starImages(scene, view, render::MarchSettings{});
                render::addStarImages(images, frame);
                times.push_back(secondsSince(t0));
                pixels = 0;
                for (const render::StarImage& im : images) pixels += im.rect.pixels();
            }
            result.rows.push_back({size, count, medianOf(times), medianOf(pass), pixels});
            std::fprintf(stderr, "bench stars: %d px, %d stars: %.4f s\n", size, count, result.rows.back().seconds);
        }
    }
    return result;
}

std::string formatStarBench(const StarBenchResult& r) {
    std::string out = "| dome | stars | footprint pixels | stars s | one pass over the frame s | stars / pass |\n";
    out += "|---:|---:|---:|---:|---:|---:|\n";
    char line[256];
    for (const StarBenchRow& row : r.rows) {
        std::snprintf(line, sizeof line, "| %d | %d | %lld | %.4f | %.4f | %.2f |\n", row.size, row.stars, row.pixels,
                      row.seconds, row.passSeconds, row.seconds / row.passSeconds);
        out += line;
    }
    return out;
}

}  // namespace dustdome::sequence
