#include "dustdome/sequence/frame_bench.h"

#include "dustdome/base/error.h"
#include "dustdome/sequence/sequence.h"
#include "dustdome/timeline/show.h"

#include <algorithm>
#include <cstdio>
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
    for (int size : o.sizes) {
        for (scene::QualityPreset preset : o.presets)
        for (const bool exact : sources) {
            ro.size = size;
            ro.quality = preset;
            ro.exactSource = exact;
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
            FrameBenchRow row{size, preset, exact, medianTimings(t),
                              n % 2 ? totals[n / 2] : 0.5 * (totals[n / 2 - 1] + totals[n / 2])};
            std::fprintf(stderr, "bench frame: %d px %s%s: %.3f s\n", size,
                         std::string(scene::toString(preset)).c_str(), exact ? " (exact source)" : "",
                         row.medianTotal);
            result.rows.push_back(row);
        }
    }
    std::error_code ec;
    fs::remove_all(scratch, ec);
    return result;
}

std::string formatFrameBench(const FrameBenchResult& r) {
    std::string out = "Device: " + r.device + "\n\n";
    out += "| size | preset | source | prepare s | ray-casting s | resampling s | color s | EXR writing s | total s | speed-up |\n";
    out += "|---:|---|---|---:|---:|---:|---:|---:|---:|---:|\n";
    char buf[320];
    for (std::size_t i = 0; i < r.rows.size(); ++i) {
        const FrameBenchRow& row = r.rows[i];
        // The lit volume's row against the exact source's of the same configuration, when both ran.
        char speedup[32] = "";
        if (!row.exactSource && i + 1 < r.rows.size() && r.rows[i + 1].exactSource && row.medianTotal > 0)
            std::snprintf(speedup, sizeof speedup, "%.2fx", r.rows[i + 1].medianTotal / row.medianTotal);
        std::snprintf(buf, sizeof buf, "| %d | %s | %s | %.3f | %.3f | %.3f | %.3f | %.3f | %.3f | %s |\n",
                      row.size, std::string(scene::toString(row.preset)).c_str(),
                      row.exactSource ? "exact" : "lit volume", row.median.prepare,
                      row.median.rayCasting, row.median.resampling, row.median.color,
                      row.median.writing, row.medianTotal, speedup);
        out += buf;
    }
    return out;
}

}  // namespace dustdome::sequence
