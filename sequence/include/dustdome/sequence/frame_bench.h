#pragma once
// `dustdome bench frame`: seconds per delivered domemaster frame of a show at several sizes and
// quality presets, split into the phases of FrameTimings (issue 7 item 7). Each configuration
// renders `repetitions` frames after one warm-up frame (which prepares the volumes and tables),
// and reports the median of each phase.
#include "dustdome/sequence/frame_renderer.h"

#include <filesystem>
#include <string>
#include <vector>

namespace dustdome::timeline {
class Show;
}

namespace dustdome::sequence {

struct FrameBenchOptions {
    std::vector<int> sizes{1024, 2048, 4096};
    std::vector<scene::QualityPreset> presets{scene::QualityPreset::Draft,
                                              scene::QualityPreset::Preview,
                                              scene::QualityPreset::Final};
    int repetitions = 3;
    std::int64_t frame = 0;  // the show frame rendered (the camera moves between repetitions
                             // only if the show animates it: frames frame, frame+1, ...)
    bool cpu = false;
    // Each configuration with the lit volume and with the exact per-sample source, side by side
    // (the lit volume's speed-up measured in one run).
    bool compareSources = true;
    // Each configuration also with the stars drawn on the CPU (FrameRendererOptions::cpuStars,
    // the rows they span read back and written again), beside the GPU's drawing.
    bool compareStars = false;
    std::filesystem::path scratch;  // where the EXR files are written (removed afterwards)
};

struct FrameBenchRow {
    int size = 0;
    scene::QualityPreset preset{};
    bool exactSource = false;
    bool cpuStars = false;
    FrameTimings median;
    double medianTotal = 0;  // median of the per-frame totals (not the sum of the medians)
};

struct FrameBenchResult {
    std::string device;  // "GPU: <GL_RENDERER>" or "CPU reference"
    std::vector<FrameBenchRow> rows;
};

FrameBenchResult runFrameBench(const timeline::Show& show, const FrameBenchOptions& options);
std::string formatFrameBench(const FrameBenchResult& result);  // a Markdown table

// `dustdome bench stars`: the time to draw stars on a domemaster (render::starImages and their
// addition, as FrameRenderer draws them after resampling) at several sizes and star counts, with
// the show's dust between the camera and the stars (each star's transmittance is a CPU march).
// The stars are copies of the show's first star, spread over the dome at its distance. The
// baseline, timed in the same run: one pass over the frame's pixels (adding a constant), the
// least any full-frame step costs.
struct StarBenchOptions {
    std::vector<int> sizes{1024, 2048, 4096};
    std::vector<int> starCounts{1, 5, 40};
    int repetitions = 7;
    std::int64_t frame = 0;
};
struct StarBenchRow {
    int size = 0;
    int stars = 0;
    double seconds = 0;      // median
    double passSeconds = 0;  // the baseline's median
    long long pixels = 0;    // pixels the footprints cover
};
struct StarBenchResult {
    std::vector<StarBenchRow> rows;
};
StarBenchResult runStarBench(const timeline::Show& show, const StarBenchOptions& options);
std::string formatStarBench(const StarBenchResult& result);  // a Markdown table

}  // namespace dustdome::sequence
