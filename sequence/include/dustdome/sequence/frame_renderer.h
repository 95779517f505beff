#pragma once
// The frame pipeline (DESIGN.md "Data flow", issue 17): one object from an evaluated scene to a
// finished, stamped frame, and the only one. `dustdome render`, `still` (every view), `demo`, the
// farm's tasks, the live preview and the tests all render through it:
//
//   ScenePreparer (only what changed) → the march settings (render::frameMarchSettings: the
//   quality preset and the automatic multires rule; an explicit multires choice of the preview
//   overrides the rule) → the views the frame needs, ray-cast tile by tile (the cube faces a
//   domemaster samples, or the domemaster itself, or a perspective image, or all six faces) →
//   the stars' images → cube to fisheye (GPU resampler, or the CPU's) → exposure and OCIO →
//   stamps → atomic writes.
//
// A blocking frame and a progressively refined one (the preview's) are the same computation:
// render() is begin() and refine() until the frame is complete, so a refined preview frame is
// the delivered frame pixel for pixel. One GL context, ray-caster, resampler and preparer live
// across frames, so that between frames only what changed is recomputed.
#include "dustdome/color/config.h"
#include "dustdome/color/processors.h"
#include "dustdome/fisheye/dome_interior.h"
#include "dustdome/fisheye/guides.h"
#include "dustdome/image/exr.h"
#include "dustdome/render/gpu_renderer.h"
#include "dustdome/render/scene_preparer.h"
#include "dustdome/scene/scene.h"

#include <epoxy/gl.h>

#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace dustdome::timeline {
class Show;
}

namespace dustdome::sequence {

// What a frame shows.
enum class FrameView {
    Dome,         // the domemaster (DESIGN.md "Conventions")
    Perspective,  // the camera's perspective image (camera.perspective_fov)
    Cube,         // the six cube faces in dome space (the tilt applied), side by side
};

// How a domemaster is made. CubeFaces (the default, the batch renderer's): the cube faces the
// dome samples, resampled. Direct: the domemaster ray-cast itself (fisheye::domemasterView), one
// ray per pixel centre inside the circle, for a 180° dome π/4 N² rays instead of 3 (2N/π)², and
// no resampling; it differs from the cube-face frame by the resampling's interpolation (the
// stars' footprints are drawn in the fisheye instead of the faces). The face size then scales the
// domemaster: N · faceSize / fullResolutionFaceSize (so that the quality ladder works alike).
enum class DomePath { CubeFaces, Direct };

struct FrameRendererOptions {
    // Where the frame is ray-cast. By default on the GPU in a headless GL context made here; when
    // none can be made the constructor throws, listing each EGL attempt, unless
    // allowCpuFallback (then the CPU reference, with a note on stderr). cpuOnly: the CPU
    // reference ray-caster and resampler, no GL at all. useCurrentContext: the caller's current
    // GL 4.5 context (the preview's window, tests).
    bool cpuOnly = false;
    bool allowCpuFallback = false;
    bool useCurrentContext = false;
    bool quietFallback = false;  // no stderr note when falling back to the CPU
    std::optional<std::filesystem::path> ocioConfig;  // --ocio; else $OCIO, else the built-in one
    std::optional<scene::QualityPreset> quality;      // overrides the show's
    std::optional<int> size;                          // overrides the show's domemaster size
    int faceSize = 0;                                 // 0: fisheye::fullResolutionFaceSize
    int supersample = 2;                              // stratified n x n per domemaster pixel
    DomePath domePath = DomePath::CubeFaces;
    // The exact per-sample source instead of the lit volume (render::MarchSettings::exactSource):
    // --exact-source, the reference of the lit volume's error and speed.
    bool exactSource = false;
    // The stars drawn on the CPU (render::pointImage: on a domemaster resampled on the GPU the
    // rows they span read back and written again; on a ray-cast view into its image) instead of
    // on the GPU (render::GpuPointImages, every view): --cpu-stars, the reference of the GPU
    // drawing's speed and pixels.
    bool cpuStars = false;
    // Each pixel's march steps shifted by its fixed jitter (render::MarchSettings::jitter);
    // false: the samples at the steps' midpoints (`still --no-jitter`, the banding's comparison;
    // tests whose views must march the same samples for the same ray).
    bool jitter = true;
    // The scattering tables' grid, photons and seed (tests use small ones); the cache folder
    // is $DUSTDOME_CACHE_DIR or the default (optics/table_cache.h) unless set.
    optics::ScatteringTableParams tableParams;
    std::filesystem::path cacheDirectory;
};

// One frame to render of an evaluated scene.
struct FrameRequest {
    FrameView view = FrameView::Dome;
    int width = 1024, height = 576;  // Perspective: the image (before the coarse level)
    // The preview's adaptive quality while things move: level k renders 1/2^k of the pixels per
    // axis (cube faces, the direct domemaster or the perspective image; a domemaster keeps its
    // size) with a march step 2^k times longer, about 8^k times fewer samples. 0: the frame as
    // delivered.
    int coarseLevel = 0;
    // An explicit number of multires levels (the preview's `multires` key) instead of the
    // automatic rule's.
    std::optional<int> multiresLevels;
    bool drawStars = true;  // false only for measurements of the dust alone (bench preview)
    // The exposure meter's frames (sequence/exposure.h): the nebula alone, small and fast. No
    // background; a domemaster size and a quality preset instead of the options' and the show's.
    bool drawBackground = true;
    std::optional<int> domeSize;
    std::optional<scene::QualityPreset> quality;
    // begin(): tiles of tileSize² pixels of each view (0: one tile per view, as render()).
    int tileSize = 0;
    // Called after each tile (each cube face of a frame rendered whole) with the tiles done and
    // their number: progress inside a long frame (issue 20 item 4).
    std::function<void(int done, int total)> onTile;
};

// The colour transforms a frame is delivered through, from the evaluated state: the EXR's
// scene-linear space with the exposure, and the preview's display and view. The frame pipeline
// and `dustdome validate` build them alike (issue 20: a colour space render would refuse passed
// validate).
color::SceneLinearOptions deliveryColorOptions(const scene::SceneState& state);
color::DisplayOptions previewColorOptions(const scene::SceneState& state);
// Each colour name of the state that `config` lacks, as the transforms' errors say it ("the OCIO
// built-in config has no color space 'ACES2065' for the EXR frames (did you mean
// 'ACES2065-1'?) ..."), keyed by the show's parameter path ("output.exr_colorspace").
std::vector<std::pair<std::string, std::string>> colorSettingErrors(const scene::SceneState& state,
                                                                    const color::ColorConfig& config);
// Throws timeline::ShowError with each of the show's colorSettingErrors at its key's line (the
// colour names are not animated: its first frame's).
void checkColorSettings(const timeline::Show& show, const color::ColorConfig& config);

// The files a state names (volumes, the background, the star catalog), each opened as render
// opens it: a volume's header or sidecar (volumes::probeVolume; an emission file must have an
// emission grid), the background image (render::loadBackground), the catalog
// (sky::StarCatalog::read). Each failure's message keyed by its parameter path
// ("nebula.dust.file"). `dustdome validate` and `dustdome render` (before its first frame) both
// check through checkShowFiles (issue 20 item 2: validate said ok where render failed).
std::vector<std::pair<std::string, std::string>> showFileErrors(const scene::SceneState& state);
// Throws timeline::ShowError with each error at its key's line (the file keys are not animated:
// the first frame's).
void checkShowFiles(const timeline::Show& show);

// Wall-clock seconds per phase of one frame.
// How a `quality: reference` frame came out (accuracy::renderReferenceToNoise per view): the
// worst view's noise, and the paths per pixel and channel the views took.
struct ReferenceResult {
    double noise = 0;   // the largest accuracy::relativeNoise of the frame's views
    double target = 0;  // quality.noise, as a fraction
    int minSamples = 0, maxSamples = 0;
    bool met = false;   // every view reached the target (else the paths' cap stopped one)
};

struct FrameTimings {
    double prepare = 0;     // ScenePreparer (volumes, depths, tables when they changed)
    double rayCasting = 0;  // the views (cube faces, fisheye or perspective) and the stars
    double resampling = 0;  // cube to fisheye (and the frame's assembly)
    double color = 0;       // exposure + OCIO (delivery and preview)
    double writing = 0;     // EXR (and PNG) encoding and the atomic writes
    // Not a time: the values a half EXR clamped to ±65504 (image::writeExr; docs/color.md).
    std::size_t clampedToHalf = 0;
    double total() const { return prepare + rayCasting + resampling + color + writing; }
};

// What to write for one frame. Empty paths are skipped. The EXR is scene-linear; PNG, TIFF and
// JPEG hold the display-referred preview (8 bits dithered), opaque over black.
struct FrameFiles {
    std::filesystem::path exr;
    std::filesystem::path png;
    std::filesystem::path tiff;
    std::filesystem::path jpeg;
    image::ExrPixelType exrPixelType = image::ExrPixelType::Half;
    // Depths and JPEG quality; empty: the show's output.png_bits, tiff_bits, jpeg_quality.
    std::optional<int> pngBits, tiffBits, jpegQuality;
    // Review only (`still --guides`, `render --guides`): the dome guides
    // (fisheye::drawDomeGuides with the show's audience zones) drawn on a domemaster's review
    // files, the 8-bit PNG and the JPEG, and on the preview deliver() hands back (contact
    // sheets, movies), stamped k_stampGuides; never on the EXR, a TIFF or a 16-bit PNG.
    bool guides = false;
    // Extra stamps (EXR string attributes and PNG tEXt chunks); the standard ones of frames.h
    // (show, frame, time, parameters, version, show hash, quality, renderer, view, colour space)
    // are always set.
    std::map<std::string, std::string> extraStamps;
};

class FrameRenderer {
public:
    // Throws dustdome::Error when no GL context can be made (see FrameRendererOptions).
    explicit FrameRenderer(const FrameRendererOptions& options = {});
    ~FrameRenderer();
    FrameRenderer(const FrameRenderer&) = delete;
    FrameRenderer& operator=(const FrameRenderer&) = delete;

    // The frame in the working space: scene-linear, premultiplied RGBA (alpha the circle's
    // coverage for a domemaster, 1 for perspective and cube images), no exposure. Abandons a
    // refinement in progress.
    image::Image render(const scene::SceneState& state, const FrameRequest& request = {},
                        FrameTimings* timings = nullptr);
    // The same frame, kept where it was made (texture(), lastFrame()): no read-back from the GPU
    // (the preview shows the texture).
    void renderInPlace(const scene::SceneState& state, const FrameRequest& request = {},
                       FrameTimings* timings = nullptr);

    // Progressive refinement (the preview's; docs/preview.md "Adaptive quality"): the frame of
    // render(state, request), a tile at a time, so that a window stays responsive. The state is
    // prepared now; the last frame stays (texture(), lastFrame()) until the new one is
    // complete. Tiles are rendered with the margin that multires levels need, so the result is
    // render()'s pixel for pixel.
    void begin(const scene::SceneState& state, const FrameRequest& request);
    // Renders tiles until `budgetSeconds` of wall time have passed (at least one tile); the call
    // after the last tile assembles the frame (resampling a domemaster), which becomes the last
    // frame, and returns true. Throws what the renderer throws (the refinement is abandoned).
    bool refine(double budgetSeconds);
    void abandon();
    bool refining() const;
    int tilesDone() const;
    int tileCount() const;

    // The last complete frame (render() or a finished refinement), channels R, G, B, A.
    image::Image lastFrame() const;
    // The last complete frame's, when it was rendered at quality: reference; stamped in its files
    // (dustdome:referenceNoise, dustdome:referenceSamples) by deliver().
    std::optional<ReferenceResult> lastReference() const;
    // The same as an RGBA32F texture, row 0 the top row, without leaving the GPU where the frame
    // was made there; 0 on the CPU. Valid until the next frame completes.
    GLuint texture();
    int width() const;  // of the last frame
    int height() const;
    // The settings the last frame was marched with (begin() sets them).
    const render::MarchSettings& marchSettings() const;

    // Colour-converts `frame` (from render() for `state`) and writes the files. When previewOut
    // is given it receives the display-referred preview as the PNG holds it before quantization
    // (opaque over black, alpha 1: image::flattenOverBlack) even when no PNG is written. `view` is
    // what the frame shows (stamped).
    void deliver(const scene::SceneState& state, const image::Image& frame, const FrameFiles& files,
                 FrameTimings* timings = nullptr, image::Image* previewOut = nullptr,
                 FrameView view = FrameView::Dome);

    // render() + deliver().
    FrameTimings renderFrame(const scene::SceneState& state, const FrameFiles& files,
                             image::Image* previewOut = nullptr, const FrameRequest& request = {});

    // The preview of a working-space image through the show's display/view and exposure.
    image::Image preview(const scene::SceneState& state, const image::Image& frame) const;

    scene::QualityPreset quality(const scene::SceneState& state) const;
    int domeSize(const scene::SceneState& state) const;
    bool usesGpu() const;
    // What ray-casts: the GL vendor and renderer ("Mesa llvmpipe (LLVM 15.0.6, 256 bits)"), or
    // "cpu". Stamped in every frame (k_stampRenderer).
    const std::string& rendererName() const;
    const color::ColorConfig& colorConfig() const;
    const render::PrepareStats& prepareStats() const;
    // The ray-caster's upload counts, or nothing on the CPU.
    std::optional<render::GpuRenderStats> gpuStats() const;
    // Read the ray-caster's and the resampler's compute shaders from this source tree (the
    // preview's hot reload; render::GpuRenderer::setShaderSourceRoot, fisheye::GpuResampler's).
    // Throws gl::ShaderError when resample.comp does not compile; march.comp is compiled by the
    // next render, which throws then.
    void setShaderSourceRoot(const std::filesystem::path& root);

private:
    struct Impl;
    std::unique_ptr<Impl> m_impl;
};

std::string_view toString(FrameView view);  // "dome", "perspective", "cube"

// The review guides' geometry of a state: its audience zones (the show's `guides` section) and
// the domemaster they are drawn on (`size` pixels, the state's FOV and tilt).
fisheye::AudienceZones audienceZones(const scene::SceneState& state);
fisheye::DomemasterSpec guideSpec(const scene::SceneState& state, int size);

// The dome-interior simulation of a frame (`still --view dome-sim`; the live preview draws the
// same geometry on the GPU, fisheye/dome_interior.glsl): the frame's display-referred
// domemaster preview, with the guides when `guides`, seen from `seat` on a virtual dome tilted
// by the show's guides.theatre_tilt (fisheye::domeInteriorView; the seat's own theatreTiltDeg
// is replaced). R, G, B in [0, 1].
image::Image domeSimulation(FrameRenderer& renderer, const scene::SceneState& state,
                            const fisheye::DomeSeat& seat, bool guides);

}  // namespace dustdome::sequence
