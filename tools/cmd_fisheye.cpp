// dustdome bench fisheye: CPU and GPU cube-to-domemaster resampling and the colour transforms of
// a master, at 1K, 2K and 4K. A thin wrapper over fisheye/ and core/color; figures go to
// docs/performance.md ("Fisheye and color").
#include "commands.h"

#include "dustdome/color/processors.h"
#include "dustdome/fisheye/gpu_resample.h"
#include "dustdome/fisheye/resample.h"
#include "dustdome/gl/context.h"

#include <glm/geometric.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

namespace dustdome::tools {

namespace {

struct FisheyeBenchOptions {
    std::vector<int> sizes{1024, 2048, 4096};
    int supersample = 2;
    int repeat = 3;
    bool cpu = true, gpu = true, color = true;
};

double medianSeconds(int repeat, const std::function<void()>& fn) {
    std::vector<double> t;
    for (int i = 0; i < std::max(1, repeat); ++i) {
        const auto start = std::chrono::steady_clock::now();
        fn();
        t.push_back(
            std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    }
    std::sort(t.begin(), t.end());
    return t[t.size() / 2];
}

// A smooth colour of direction at full-resolution face size (fullResolutionFaceSize).
fisheye::CubeMap benchCube(int faceSize) {
    fisheye::CubeMap cube(faceSize, {"R", "G", "B"});
    for (fisheye::CubeFace f : fisheye::k_cubeFaces)
        for (int y = 0; y < faceSize; ++y)
            for (int x = 0; x < faceSize; ++x) {
                const glm::dvec3 d = glm::normalize(
                    fisheye::faceToDirection(f, {(x + 0.5) / faceSize, (y + 0.5) / faceSize}));
                image::Image& img = cube.face(f);
                img.at(x, y, 0) = float(0.5 + 0.4 * d.x * d.z);
                img.at(x, y, 1) = float(0.5 + 0.4 * d.y);
                img.at(x, y, 2) = float(0.5 + 0.4 * d.z);
            }
    return cube;
}

void runFisheyeBench(const FisheyeBenchOptions& o) {
    std::unique_ptr<gl::HeadlessContext> context;
    std::unique_ptr<fisheye::GpuResampler> gpu;
    if (o.gpu) {
        context = gl::HeadlessContext::create();
        gpu = std::make_unique<fisheye::GpuResampler>();
        std::printf("GL renderer: %s%s\n", context->info().renderer.c_str(),
                    context->info().software ? " (software)" : "");
    }
    std::printf("supersample %dx%d, median of %d runs; seconds\n", o.supersample, o.supersample,
                o.repeat);
    std::printf("%-6s %-6s %-9s %-9s %-10s %-10s %-9s %-10s\n", "master", "face", "cpu", "gpu",
                "gpu-read", "gpu-upload", "to-aces", "to-srgb");
    const color::ColorConfig config = color::ColorConfig::builtin();
    const color::SceneLinearTransform toAces(config);
    const color::DisplayTransform toSrgb(config);
    for (int size : o.sizes) {
        const fisheye::DomemasterSpec spec{.size = size};
        const int faceSize = fisheye::fullResolutionFaceSize(spec);
        const fisheye::CubeMap cube = benchCube(faceSize);
        const fisheye::ResampleOptions options{.supersample = o.supersample};
        double cpuS = NAN, gpuS = NAN, readS = NAN, uploadS = NAN, acesS = NAN, srgbS = NAN;
        image::Image master;
        if (o.cpu)
            cpuS = medianSeconds(
                o.repeat, [&] { master = fisheye::resampleToDomemaster(cube, spec, options); });
        if (gpu) {
            gl::Texture tex;
            uploadS = medianSeconds(1, [&] {
                tex = fisheye::uploadCubeMap(cube);
                glFinish();
            });
            const std::size_t bytes = std::size_t(size) * std::size_t(size) * 4 * sizeof(float);
            const gl::Buffer out = gl::Buffer::ofSize(bytes);
            gpu->dispatch(tex.id(), spec, options, out);  // warm-up: first-use compilation
            glFinish();
            gpuS = medianSeconds(o.repeat, [&] {
                gpu->dispatch(tex.id(), spec, options, out);
                glFinish();
            });
            image::Image read(size, size, {"R", "G", "B", "A"});
            readS = medianSeconds(o.repeat, [&] {
                glGetNamedBufferSubData(out.id(), 0, GLsizeiptr(bytes), read.pixels.data());
            });
            if (master.pixels.empty()) master = std::move(read);
        }
        if (o.color && !master.pixels.empty()) {
            acesS = medianSeconds(o.repeat, [&] {
                image::Image copy = master;
                toAces.apply(copy);
            });
            srgbS = medianSeconds(o.repeat, [&] {
                image::Image copy = master;
                toSrgb.apply(copy);
            });
        }
        std::printf("%-6d %-6d %-9.3f %-9.3f %-10.3f %-10.3f %-9.3f %-10.3f\n", size, faceSize,
                    cpuS, gpuS, readS, uploadS, acesS, srgbS);
        std::fflush(stdout);
    }
}

}  // namespace

void addFisheyeCommands(CLI::App&, CLI::App& bench, CommandContext&) {
    auto options = std::make_shared<FisheyeBenchOptions>();
    auto* cmd = bench.add_subcommand(
        "fisheye", "Cube-to-domemaster resampling (CPU and GPU) and colour transforms at 1K/2K/4K");
    cmd->add_option("--sizes", options->sizes, "Domemaster sizes in pixels")->delimiter(',');
    cmd->add_option("--supersample", options->supersample, "n for n x n samples per pixel")
        ->check(CLI::Range(1, 16));
    cmd->add_option("--repeat", options->repeat, "Runs per measurement (the median is printed)")
        ->check(CLI::Range(1, 100));
    cmd->add_flag("!--no-cpu", options->cpu, "Skip the CPU resampler");
    cmd->add_flag("!--no-gpu", options->gpu, "Skip the GPU resampler");
    cmd->add_flag("!--no-color", options->color, "Skip the colour transforms");
    cmd->callback([options] { runFisheyeBench(*options); });
}

}  // namespace dustdome::tools
