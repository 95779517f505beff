#include "dustdome/sequence/frame_renderer.h"

#include "dustdome/base/error.h"
#include "dustdome/base/hash.h"
#include "dustdome/base/version.h"
#include "dustdome/color/processors.h"
#include "dustdome/fisheye/cube.h"
#include "dustdome/fisheye/domemaster.h"
#include "dustdome/fisheye/gpu_resample.h"
#include "dustdome/fisheye/resample.h"
#include "dustdome/gl/context.h"
#include "dustdome/image/png.h"
#include "dustdome/optics/table_cache.h"
#include "dustdome/render/auto_quality.h"
#include "dustdome/render/cube_render.h"
#include "dustdome/scene/scene_json.h"
#include "dustdome/sequence/frames.h"

#include <glm/matrix.hpp>

#include <chrono>
#include <cinttypes>
#include <cstdio>

namespace dustdome::sequence {

namespace {
using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) {
    return std::chrono::duration<double>(Clock::now() - t0).count();
}
std::string hex16(std::uint64_t v) {
    char buf[17];
    std::snprintf(buf, sizeof buf, "%016" PRIx64, v);
    return buf;
}
}  // namespace

struct FrameRenderer::Impl {
    FrameRendererOptions options;
    color::ColorConfig config;
    optics::ScatteringTableCache cache;
    render::ScenePreparer preparer;
    std::unique_ptr<gl::HeadlessContext> context;
    std::unique_ptr<render::GpuRenderer> gpu;
    std::unique_ptr<fisheye::GpuResampler> resampler;

    explicit Impl(const FrameRendererOptions& o)
        : options(o), config(color::ColorConfig::select(o.ocioConfig)),
          cache(o.cacheDirectory.empty() ? optics::defaultCacheDirectory() : o.cacheDirectory),
          preparer(cache, 4, o.tableParams) {
        if (o.cpuOnly) return;
        try {
            context = gl::HeadlessContext::create();
            gpu = std::make_unique<render::GpuRenderer>();
            resampler = std::make_unique<fisheye::GpuResampler>();
        } catch (const Error& e) {
            resampler.reset();
            gpu.reset();
            context.reset();
            if (!o.quietFallback)
                std::fprintf(stderr, "dustdome: no GL context, rendering on the CPU: %s\n", e.what());
        }
    }

    fisheye::DomemasterSpec spec(const scene::SceneState& s) const {
        fisheye::DomemasterSpec d{options.size.value_or(s.dome.size), s.dome.fovDeg, s.dome.tiltDeg};
        d.validate();
        return d;
    }
};

FrameRenderer::FrameRenderer(const FrameRendererOptions& options)
    : m_impl(std::make_unique<Impl>(options)) {}
FrameRenderer::~FrameRenderer() = default;

scene::QualityPreset FrameRenderer::quality(const scene::SceneState& s) const {
    return m_impl->options.quality.value_or(s.quality);
}
int FrameRenderer::domeSize(const scene::SceneState& s) const {
    return m_impl->options.size.value_or(s.dome.size);
}
bool FrameRenderer::usesGpu() const { return m_impl->gpu != nullptr; }
const color::ColorConfig& FrameRenderer::colorConfig() const { return m_impl->config; }
const render::PrepareStats& FrameRenderer::prepareStats() const { return m_impl->preparer.stats(); }
std::optional<render::GpuRenderStats> FrameRenderer::gpuStats() const {
    if (!m_impl->gpu) return std::nullopt;
    return m_impl->gpu->stats();
}

image::Image FrameRenderer::renderDome(const scene::SceneState& state, FrameTimings* timings) {
    Impl& m = *m_impl;
    FrameTimings t;
    auto t0 = Clock::now();
    const render::RenderScene& scene = m.preparer.prepare(state);
    t.prepare = since(t0);

    const fisheye::DomemasterSpec dome = m.spec(state);
    const int face = m.options.faceSize > 0 ? m.options.faceSize : fisheye::fullResolutionFaceSize(dome);
    // The faces are rendered in dome space: cube = domeFromCamera · camera (fisheye/domemaster.h).
    const glm::dmat3 cubeToCamera = glm::transpose(fisheye::domeFromCamera(dome));
    const render::RenderCamera camera = render::renderCamera(state.camera);
    // The preset's multires levels lowered to what this scene and camera need (issue 10 item 3;
    // docs/accuracy.md "Automatic multires levels"): one camera position for all faces.
    const render::MarchSettings settings =
        render::autoMarchSettings(render::presetSettings(quality(state)), scene, camera.position);

    t0 = Clock::now();
    const image::CubeMap cube = render::renderCube(scene, camera, cubeToCamera, face,
                                                   fisheye::neededFaceRects(dome.fovDegrees, face),
                                                   settings, m.gpu.get());
    t.rayCasting = since(t0);

    t0 = Clock::now();
    const fisheye::ResampleOptions ro{.supersample = m.options.supersample};
    image::Image img;
    if (m.resampler) {
        const gl::Texture tex = fisheye::uploadCubeMap(cube);
        img = m.resampler->resample(tex.id(), dome, ro);
    } else {
        img = fisheye::resampleToDomemaster(cube, dome, ro);
    }
    t.resampling = since(t0);
    if (timings) {
        timings->prepare = t.prepare;
        timings->rayCasting = t.rayCasting;
        timings->resampling = t.resampling;
    }
    return img;
}

image::Image FrameRenderer::preview(const scene::SceneState& state, const image::Image& dome) const {
    image::Image p = dome;
    color::DisplayOptions d;
    d.display = state.output.ocioDisplay;
    d.view = state.output.ocioView;
    d.exposureStops = state.camera.exposure;
    color::DisplayTransform(m_impl->config, d).apply(p);
    return p;
}

void FrameRenderer::deliver(const scene::SceneState& state, const image::Image& dome,
                            const FrameFiles& files, FrameTimings* timings,
                            image::Image* previewOut) {
    Impl& m = *m_impl;
    double colorTime = 0, writeTime = 0;

    std::map<std::string, std::string> stamps = files.extraStamps;
    stamps[k_stampShow] = state.show.name;
    stamps[k_stampParameters] = scene::toJson(state);
    stamps[k_stampVersion] = std::string(versionString());
    stamps[k_stampShowHash] = hex16(state.show.sourceHash);
    stamps[k_stampQuality] = std::string(scene::toString(quality(state)));

    // The display-referred preview: the show's display and view, exposure before the view.
    if (!files.png.empty() || previewOut) {
        auto t0 = Clock::now();
        image::Image p = preview(state, dome);
        colorTime += since(t0);
        if (!files.png.empty()) {
            t0 = Clock::now();
            image::PngWriteOptions po;
            po.bitDepth = state.output.pngBits;
            po.text = stamps;
            po.text[k_stampFrame] = std::to_string(state.time.frame);
            char time[64];
            std::snprintf(time, sizeof time, "%.9g", state.time.seconds);
            po.text[k_stampTime] = time;
            image::writePng(files.png, p, po);
            writeTime += since(t0);
        }
        if (previewOut) *previewOut = std::move(p);
    }

    // Delivery: scene-linear in the show's EXR space (ACES2065-1 by default), exposure applied.
    if (!files.exr.empty()) {
        auto t0 = Clock::now();
        image::Image img = dome;
        color::SceneLinearOptions lin;
        lin.space = state.output.exrColorspace;
        lin.exposureStops = state.camera.exposure;
        const color::SceneLinearTransform toDelivery(m.config, lin);
        toDelivery.apply(img);
        colorTime += since(t0);

        t0 = Clock::now();
        image::ExrWriteOptions exr;
        exr.pixelType = files.exrPixelType;
        exr.attributes.strings = stamps;
        exr.attributes.strings[k_stampColorspace] = toDelivery.space();
        exr.attributes.strings["dustdome:view"] = "dome";
        exr.attributes.ints[k_stampFrame] = int(state.time.frame);
        exr.attributes.floats[k_stampTime] = float(state.time.seconds);
        exr.attributes.chromaticities = toDelivery.chromaticities();
        image::writeExr(files.exr, img, exr);
        writeTime += since(t0);
    }
    if (timings) {
        timings->color = colorTime;
        timings->writing = writeTime;
    }
}

FrameTimings FrameRenderer::renderFrame(const scene::SceneState& state, const FrameFiles& files,
                                        image::Image* previewOut) {
    FrameTimings t;
    const image::Image dome = renderDome(state, &t);
    deliver(state, dome, files, &t, previewOut);
    return t;
}

}  // namespace dustdome::sequence
