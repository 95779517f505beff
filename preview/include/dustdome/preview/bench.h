#pragma once
// `dustdome bench preview`: the preview's frame rate on the code path of its window (the frame
// pipeline in the window's context: evaluate, prepare, GPU cube faces, GPU fisheye; then the OCIO
// GPU display pass), drawn into an offscreen
// framebuffer instead of a window, at each level of the adaptive quality ladder. Needs a current
// GL 4.5 context.
#include "dustdome/preview/app.h"

#include <array>
#include <cstddef>
#include <filesystem>
#include <string>

namespace dustdome::preview {

struct PreviewBenchOptions {
    std::filesystem::path show = "shows/default.yaml";
    int size = 512;                 // domemaster edge
    std::string quality = "draft";  // the refined frame's preset
    int frames = 8;                 // frames played per run (the camera moves every frame)
    int repetitions = 3;            // runs; medians over all frames of all runs
    // The refined frame in tiles, as the window renders it once all is still (PreviewOptions).
    int tileSize = 64;
    double refineBudgetSeconds = 1.0 / 30.0;
    bool direct = false;  // DomePath::Direct instead of the batch renderer's cube faces
};

struct PreviewBenchLevel {
    int faceSize = 0;
    double stepVoxels = 0;
    double fps = 0;                     // 1 / median frame time
    double frameMs = 0, prepareMs = 0;  // medians: whole frame; evaluate + prepare
    double domeMs = 0, displayMs = 0;   // ray-cast + resample; OCIO display pass
};

// The refined frame rendered progressively: loop iterations of refine(budget) and the display
// pass; an input waits at most one iteration.
struct PreviewBenchRefine {
    int tiles = 0;
    std::size_t iterations = 0;   // over all frames
    double frameMs = 0;           // median: all iterations of a frame (refined frame to screen)
    double iterationMs = 0;       // median iteration
    double p95IterationMs = 0;    // 95th percentile of the iterations
    double worstIterationMs = 0;  // the longest iteration of all: the worst input latency
};

struct PreviewBenchResult {
    std::array<PreviewBenchLevel, k_coarsestLevel + 1> levels;  // level 0: refined
    PreviewBenchRefine refine;
    std::string renderer;  // GL_RENDERER
    // With direct: the refined direct frame against the cube-face frame of the same state,
    // sqrt(Σ (direct − cube)² / Σ cube²) over the RGB of the pixels fully inside the circle,
    // for the first frame (the trade of DomePath::Direct, measured).
    double directVsCubeRms = 0;
};

PreviewBenchResult runPreviewBench(const PreviewBenchOptions& options);
std::string formatPreviewBench(const PreviewBenchOptions& options, const PreviewBenchResult& r);

}  // namespace dustdome::preview
