#pragma once
// `dustdome bench render`: the paper's headline table (paper 000 section 6: 512x512 from a 128³
// generated nebula on a GeForce 6800 Ultra: 7.5 fps with 1 star and multires off, 6.1 fps with
// 3 levels, 4.7, 3.6, 2.5, 1.9 fps with 2, 3, 4, 5 stars), measured on this machine, with a
// trivial one-fetch ray march of the same rays as the machine's limit.
// `dustdome bench presets`: each quality preset's error against the CPU reference and its time,
// and the effect of each quality knob.
#include "dustdome/image/exr.h"

#include <glm/vec3.hpp>

#include <filesystem>
#include <string>
#include <vector>

namespace dustdome::render {

// How far an image is from a reference: sqrt(Σ (a − b)² / Σ b²) over every pixel and channel,
// and the same within each blockSize² block, the worst of the blocks that hold at least
// k_errorBlockFloor of the brightest block's Σ b² (a block of almost nothing has no visible
// error; docs/rendering.md "The lit volume").
struct ImageError {
    double rms = 0.0;
    double worstBlock = 0.0;
};
inline constexpr double k_errorBlockFloor = 1e-3;
ImageError imageError(const image::Image& image, const image::Image& reference, int blockSize = 8);

struct RenderBenchRow {
    std::string name;
    int stars = 1;
    int multires = 0;
    bool exactSource = false;  // the per-sample kernel instead of the lit volume
    double paperFps = 0;          // the paper's figure on its GPU
    std::vector<double> seconds;  // one entry per repetition
    double medianFps() const;
    double samplesPerSecond = 0;  // ray-march samples (steps) per second, median run
    // The trivial kernel's time over this configuration's time, each repetition timed right
    // after a trivial run (so that a shared machine's load changes cancel); the median.
    double vsTrivial = 0;
    // The lit volume's rows: the bake's share of the frame's time (a frame whose camera moved
    // against one whose did not, the median of the pairs), and the image's error against the
    // exact per-sample kernel's.
    double bakeShare = 0;
    // The bake alone (a render of an empty region from a moved camera, to glFinish; as bench
    // bake), the median, and that over the frame's median time: a direct measurement of its
    // share, where bakeShare is a difference of two frames' times (noisy on a loaded machine).
    double bakeSeconds = 0;
    double bakeTimedShare = 0;
    ImageError errorVsExact;
};

struct RenderBenchResult {
    std::string renderer;  // GL_RENDERER
    std::vector<RenderBenchRow> rows;
    RenderBenchRow trivial;  // the one-fetch kernel
    // The paper's two fetches per step alone (trivial_march.comp with TABLE_FETCH): the most a
    // kernel of its algorithm can reach on this machine.
    RenderBenchRow floor;
    double setupSeconds = 0;  // generating the nebula, its illumination and the table
    double stepVoxels = 0;    // the march step of every row, in voxels
    double minTransmittance = 0;
    int size = 0, resolution = 0, repetitions = 0;
    // The GPU table's ChannelTable::maxError and maxErrorInStandardErrors.
    double tableError = 0, tableErrorInStandardErrors = 0;
    double samplesPerFrame = 0;  // steps of the level-0 rays (without skipping or termination)
};

struct RenderBenchOptions {
    int size = 512;
    int resolution = 128;
    int repetitions = 5;
    // The march step in voxels; 0: the draft preset's (presetSettings), the paper's voxel-length
    // steps (paper 000 section 5).
    double stepVoxels = 0;
    double minTransmittance = 0;  // 0: the draft preset's
    bool quick = false;           // smaller sizes for a smoke run
    int maxStars = 5;             // configurations with more stars are left out
    // Non-empty: march.comp and trivial_march.comp from this source tree (shader development).
    std::filesystem::path shaderRoot;
};

// Needs a current GL context. Prints nothing; the tool formats the result.
RenderBenchResult runRenderBench(const RenderBenchOptions& options);

std::string formatRenderBench(const RenderBenchResult& r);

// `dustdome bench bake`: the lit volume's bake alone (issue 19; docs/performance.md "The lit
// volume"), per star count of the pass, with and without the object-space multiple scattering in
// it: a render of an empty region from a camera moved by a hair bakes and marches nothing, timed
// to glFinish.
struct BakeBenchOptions {
    int resolution = 128;  // nebula voxels per edge
    int repetitions = 7;   // timed bakes per row (median)
    bool multiple = true;  // also the rows with the object-space multiple scattering baked in
    // Non-empty: bake.comp from this source tree (shader development: a variant's time).
    std::filesystem::path shaderRoot;
};

struct BakeBenchRow {
    int stars = 1;
    bool multiple = false;
    std::vector<double> seconds;  // one bake each
};

struct BakeBenchResult {
    std::string renderer;  // GL_RENDERER
    int resolution = 0, repetitions = 0;
    double occupiedFraction = 0;  // level-0 voxels inside occupancy blocks with dust around
    std::vector<BakeBenchRow> rows;
};

// Needs a current GL context.
BakeBenchResult runBakeBench(const BakeBenchOptions& options);
std::string formatBakeBench(const BakeBenchResult& r);

// `dustdome bench presets`.
struct PresetBenchOptions {
    int resolution = 64;     // nebula voxels per edge
    int errorSize = 96;      // image size for the comparisons with the CPU reference
    int timeSize = 512;      // image size for the timings
    int repetitions = 3;     // timed runs per preset (median)
    double referenceStep = 0.125;  // the CPU reference's step, in voxels
    bool quick = false;
    // Non-empty: march.comp from this source tree (shader development: a variant's error and time).
    std::filesystem::path shaderRoot;
};

struct PresetBenchRow {
    std::string name;    // "draft", or the knob and its value
    std::string group;   // "preset", "step", "termination", "multires", "table", "face"
    double rmsError = 0;         // relative RMS error against the reference (see formatter)
    double seconds = 0;          // median GPU time of one timeSize² frame (0: not timed)
};

struct PresetBenchResult {
    std::string renderer;
    std::vector<PresetBenchRow> rows;
    PresetBenchOptions options;
};

// Needs a current GL context.
PresetBenchResult runPresetBench(const PresetBenchOptions& options);
std::string formatPresetBench(const PresetBenchResult& r);

// `dustdome bench lit-zones`: the lit volume's error against the exact per-sample source, and
// its time, for sizes of its exact zones around the stars and the camera (docs/rendering.md
// "The lit volume": how the defaults were chosen).
struct LitZoneBenchOptions {
    int size = 128;
    int resolution = 128;
    int repetitions = 3;
    std::vector<double> zones{0, 2, 4, 8, 16};  // level-0 voxel edges
};

struct LitZoneBenchRow {
    int stars = 0;
    glm::dvec3 camera{0.0};
    double starZoneVoxels = 0, cameraZoneVoxels = 0;
    ImageError error;
    double timeVsExact = 0;  // the lit frame's median time over the exact source's
};

struct LitZoneBenchResult {
    std::string renderer;
    LitZoneBenchOptions options;
    std::vector<LitZoneBenchRow> rows;
};

// Needs a current GL context.
LitZoneBenchResult runLitZoneBench(const LitZoneBenchOptions& options);
std::string formatLitZoneBench(const LitZoneBenchResult& r);

}  // namespace dustdome::render
