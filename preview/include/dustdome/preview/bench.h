#pragma once
// `dustdome bench preview`: the preview's frame rate on the code path of its window (evaluate,
// prepare, GPU cube faces, GPU fisheye, OCIO GPU display pass), drawn into an offscreen
// framebuffer instead of a window, at each level of the adaptive quality ladder. Needs a current
// GL 4.5 context.
#include "dustdome/preview/frame_renderer.h"

#include <array>
#include <filesystem>
#include <string>

namespace dustdome::preview {

struct PreviewBenchOptions {
    std::filesystem::path show = "shows/default.yaml";
    int size = 512;                 // domemaster edge
    std::string quality = "draft";  // the refined frame's preset
    int frames = 8;                 // frames played per run (the camera moves every frame)
    int repetitions = 3;            // runs; medians over all frames of all runs
};

struct PreviewBenchLevel {
    int faceSize = 0;
    double stepVoxels = 0;
    double fps = 0;                     // 1 / median frame time
    double frameMs = 0, prepareMs = 0;  // medians: whole frame; evaluate + prepare
    double domeMs = 0, displayMs = 0;   // ray-cast + resample; OCIO display pass
};

struct PreviewBenchResult {
    std::array<PreviewBenchLevel, k_coarsestLevel + 1> levels;  // level 0: refined
    std::string renderer;                                       // GL_RENDERER
};

PreviewBenchResult runPreviewBench(const PreviewBenchOptions& options);
std::string formatPreviewBench(const PreviewBenchOptions& options, const PreviewBenchResult& r);

}  // namespace dustdome::preview
