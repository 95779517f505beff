#pragma once
// One delivered domemaster frame from an evaluated scene (issue 7): ScenePreparer → the cube
// faces the dome needs (render::renderCube, GPU ray-caster when there is a GL context) → cube to
// fisheye (fisheye::GpuResampler with a context, the CPU resampler otherwise) → exposure and the
// OCIO transforms (scene-linear EXR space, display/view for PNG previews) → atomic writes.
// One GL context, one ray-caster, one resampler and one ScenePreparer live across frames, so
// between frames only what changed is recomputed (ScenePreparer, GpuRenderer stats).
#include "dustdome/color/config.h"
#include "dustdome/image/exr.h"
#include "dustdome/render/gpu_renderer.h"
#include "dustdome/render/scene_preparer.h"
#include "dustdome/scene/scene.h"

#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>

namespace dustdome::sequence {

struct FrameRendererOptions {
    bool cpuOnly = false;                            // never try a GL context
    std::optional<std::filesystem::path> ocioConfig; // --ocio; else $OCIO, else the built-in one
    std::optional<scene::QualityPreset> quality;     // overrides the show's
    std::optional<int> size;                         // overrides the show's domemaster size
    int faceSize = 0;                                // 0: fisheye::fullResolutionFaceSize
    int supersample = 2;                             // stratified n x n per domemaster pixel
    bool quietFallback = false;  // no stderr note when falling back to the CPU
    // The scattering tables' grid, photons and seed (tests use small ones); the cache folder
    // is $DUSTDOME_CACHE_DIR or the default (optics/table_cache.h) unless set.
    optics::ScatteringTableParams tableParams;
    std::filesystem::path cacheDirectory;
};

// Wall-clock seconds per phase of one frame.
struct FrameTimings {
    double prepare = 0;     // ScenePreparer (volumes, depths, tables when they changed)
    double rayCasting = 0;  // the cube faces
    double resampling = 0;  // cube to fisheye
    double color = 0;       // exposure + OCIO (delivery and preview)
    double writing = 0;     // EXR (and PNG) encoding and the atomic writes
    double total() const { return prepare + rayCasting + resampling + color + writing; }
};

// What to write for one frame. Empty paths are skipped.
struct FrameFiles {
    std::filesystem::path exr;
    std::filesystem::path png;
    image::ExrPixelType exrPixelType = image::ExrPixelType::Half;
    // Extra stamps (EXR string attributes and PNG tEXt chunks); the standard ones of frames.h
    // (show, frame, time, parameters, version, show hash, quality, colour space) are always set.
    std::map<std::string, std::string> extraStamps;
};

class FrameRenderer {
public:
    explicit FrameRenderer(const FrameRendererOptions& options = {});
    ~FrameRenderer();
    FrameRenderer(const FrameRenderer&) = delete;
    FrameRenderer& operator=(const FrameRenderer&) = delete;

    // The domemaster in the working space (scene-linear, premultiplied RGBA, no exposure).
    image::Image renderDome(const scene::SceneState& state, FrameTimings* timings = nullptr);

    // Colour-converts `dome` (from renderDome for `state`) and writes the files. When
    // previewOut is given it receives the display-referred preview (straight alpha) even when
    // no PNG is written.
    void deliver(const scene::SceneState& state, const image::Image& dome, const FrameFiles& files,
                 FrameTimings* timings = nullptr, image::Image* previewOut = nullptr);

    // renderDome + deliver.
    FrameTimings renderFrame(const scene::SceneState& state, const FrameFiles& files,
                             image::Image* previewOut = nullptr);

    // The preview of a working-space image through the show's display/view and exposure.
    image::Image preview(const scene::SceneState& state, const image::Image& dome) const;

    scene::QualityPreset quality(const scene::SceneState& state) const;
    int domeSize(const scene::SceneState& state) const;
    bool usesGpu() const;
    const color::ColorConfig& colorConfig() const;
    const render::PrepareStats& prepareStats() const;
    // The ray-caster's upload counts, or nothing on the CPU.
    std::optional<render::GpuRenderStats> gpuStats() const;

private:
    struct Impl;
    std::unique_ptr<Impl> m_impl;
};

}  // namespace dustdome::sequence
