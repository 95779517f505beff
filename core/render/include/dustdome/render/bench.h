#pragma once
// `dustdome bench render`: the paper's headline table (paper 000 section 6: 512x512 from a 128³
// generated nebula on a GeForce 6800 Ultra: 7.5 fps with 1 star and multires off, 6.1 fps with
// 3 levels, 4.7, 3.6, 2.5, 1.9 fps with 2, 3, 4, 5 stars), measured on this machine, with a
// trivial one-fetch ray march of the same rays as the machine's limit.
#include <string>
#include <vector>

namespace dustdome::render {

struct RenderBenchRow {
    std::string name;
    int stars = 1;
    int multires = 0;
    double paperFps = 0;          // the paper's figure on its GPU
    std::vector<double> seconds;  // one entry per repetition
    double medianFps() const;
    double samplesPerSecond = 0;  // ray-march samples (steps) per second, median run
};

struct RenderBenchResult {
    std::string renderer;  // GL_RENDERER
    std::vector<RenderBenchRow> rows;
    RenderBenchRow trivial;  // the one-fetch kernel
    double setupSeconds = 0;  // generating the nebula, its illumination and the table
};

struct RenderBenchOptions {
    int size = 512;
    int resolution = 128;
    int repetitions = 5;
    bool quick = false;  // smaller sizes for a smoke run
};

// Needs a current GL context. Prints nothing; the tool formats the result.
RenderBenchResult runRenderBench(const RenderBenchOptions& options);

std::string formatRenderBench(const RenderBenchResult& r);

}  // namespace dustdome::render
