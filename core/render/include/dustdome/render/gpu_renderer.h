#pragma once
// The GPU ray-caster: OpenGL 4.5 compute shaders (shaders/render/march.comp) implementing the
// same model as the CPU reference (cpu_renderer.h), against which the tests check it.
#include "dustdome/image/exr.h"
#include "dustdome/render/render_scene.h"
#include "dustdome/render/view.h"

#include <filesystem>
#include <memory>
#include <optional>
#include <vector>

namespace dustdome::render {

// Counts of what the renderer (re)computed, so that tests can show that only what changed is
// recomputed between frames.
struct GpuRenderStats {
    // Dust uploads (per level and star batch: the dust travels in one texture with the batch's
    // first three star depths, with the occupancy grid once per level) and emission uploads.
    int volumeUploads = 0;
    int depthUploads = 0;   // star depth grids uploaded (per star and level)
    int tableUploads = 0;   // scattering tables S(τ, μ) uploaded
    // Per-channel tables T_c(τ_V, μ) = S(k_c τ_V, μ) computed on the CPU (channel_table.h) and
    // uploaded, when the table or the extinction ratios (R_V) change.
    int tableResamples = 0;
    int dispatches = 0;     // compute dispatches (per level and star batch)
    // Lit volumes baked (per level and star batch): once per camera position, and again when
    // the stars, the dust, the optics or the table change.
    int litBakes = 0;
    // Object-space multiple scattering solutions uploaded (multiple_scattering.h): one per new
    // solution, which the scene preparer makes when the dust, the stars or the optics change.
    int multipleScatteringUploads = 0;
};

class GpuRenderer {
public:
    // Needs a current OpenGL 4.5 context (gl::HeadlessContext or a window). Compiles the shaders;
    // throws gl::ShaderError / dustdome::Error.
    GpuRenderer();
    ~GpuRenderer();
    GpuRenderer(const GpuRenderer&) = delete;
    GpuRenderer& operator=(const GpuRenderer&) = delete;

    // The same contract as renderCpu: an RGB image, scene-linear. Volumes, depth grids and the
    // table are uploaded when their objects change (by identity); optics, stars' luminosities,
    // density scale and the camera are per-frame uniforms.
    image::Image render(const RenderScene& scene, const View& view, const MarchSettings& settings);

    // The same radiance as render() without the stars' images (settings.drawStars must be
    // false), its pixels `keep` (inside view.region) written into face `face` of `cubeTexture`
    // (an RGBA32F cube map whose faces have the view's size) at the same pixel coordinates,
    // alpha 1 where a ray was cast: the frame pipeline's cube faces, which the resampler reads
    // where they are (sequence::FrameRenderer, issue 19 item 5). Nothing is read back, a
    // background included (composited on the GPU, see march()).
    void renderIntoCubeFace(const RenderScene& scene, const View& view, const MarchSettings& settings,
                            unsigned cubeTexture, int face, const image::PixelRect& keep);

    const GpuRenderStats& stats() const { return m_stats; }
    // The per-channel table of the last render (channel_table.h), with its measured interpolation
    // error; null before the first. Tests give it to the CPU reference (RenderOptics::channelTable).
    const ChannelTable* channelTable() const;

    // Read march.comp and its includes from this source tree (root / "core/render/shaders/...")
    // instead of the embedded copies, recompiling on the next render: shader development and the
    // preview's hot reload. An empty path returns to the embedded shaders. A compile error is
    // thrown (gl::ShaderError) by the render that needs the program; the previous programs are
    // dropped either way.
    void setShaderSourceRoot(const std::filesystem::path& root);

    // Stars per compute dispatch; more stars take more dispatches, summed (superposition).
    static constexpr int k_starsPerPass = 8;
    // The edge of an occupancy block in voxels (empty-space skipping).
    static constexpr int k_occupancyBlock = 8;

private:
    // The view's radiance before the stars: on the GPU in `texture` (RGBA32F, texel (0, 0) at
    // the corner of `rect`, the view's pixels outside it zero), its star passes summed and its
    // multires levels combined there (rect: the region, and with levels the pixels around it
    // that the combination's up-sampling reaches, as combineMultires's image has them), with
    // the background seen through the dust added in the region (render/background.comp).
    struct Marched {
        unsigned texture = 0;
        image::PixelRect rect;
    };
    Marched march(const RenderScene& scene, const View& view, const MarchSettings& settings);
    // Paper 000 section 4.2 on the GPU (render/multires.comp, combineMultires's twin): the
    // levels' region-sized textures combined into level 0's.
    Marched combineLevels(const View& view, const std::vector<unsigned>& levelTextures);

    struct Impl;
    std::unique_ptr<Impl> m_impl;
    GpuRenderStats m_stats;
};

// Writes the pixels `rect` of `img` (its R, G, B and its fourth channel, or 1 where it has
// three) into layer `layer` of an RGBA32F cube-map or array texture at the same pixel
// coordinates (a cube map's layers are its faces in GL order, GL 4.5 §8.6, Table 8.27). Needs a
// current GL context. fisheye::uploadCubeMap, renderIntoCubeFace's CPU-combined faces and the
// frame's faces made on the CPU all upload through it.
void writeImageRect(unsigned texture, int layer, const image::Image& img, const image::PixelRect& rect);

}  // namespace dustdome::render
