#pragma once
// One preview frame on the GPU, by the batch renderer's path (DESIGN.md "Data flow"): the
// prepared scene ray-cast into the cube faces a domemaster needs (render::renderCube with the
// GpuRenderer), resampled to the fisheye on the GPU (fisheye::GpuResampler) into a texture that
// the display pass shows; or a perspective view from the camera. Needs a current GL 4.5 context
// (a GLFW window or gl::HeadlessContext).
#include "dustdome/fisheye/domemaster.h"
#include "dustdome/fisheye/gpu_resample.h"
#include "dustdome/gl/buffer.h"
#include "dustdome/image/exr.h"
#include "dustdome/render/gpu_renderer.h"
#include "dustdome/render/render_scene.h"
#include "dustdome/render/view.h"

#include <array>
#include <filesystem>
#include <memory>
#include <vector>

namespace dustdome::preview {

// The adaptive quality ladder (issue [preview] item 1: coarser while things move): level 0 is the
// refined frame; level k renders cube faces (or perspective images) of 1/2^k the size with a
// march step 2^k times longer, about 8^k times fewer samples.
inline constexpr int k_coarsestLevel = 3;
struct FrameQuality {
    int faceSize = 0;  // or the divisor of a perspective image's size: 2^level
    render::MarchSettings march;
};
FrameQuality qualityLevel(int fullFaceSize, const render::MarchSettings& refined, int level);

// How a dome frame is made. CubeFaces is the batch renderer's path (`dustdome render`): cube
// faces of faceSize, resampled. Direct ray-casts the domemaster itself (render::fisheyeView),
// one ray per pixel centre inside the circle: for a 180° dome π/4 N² rays instead of 3 (2N/π)²,
// and no resampling; it differs from the batch frame by the resampling's interpolation (and the
// stars' footprints are drawn in the fisheye instead of the faces). faceSize then scales the
// domemaster: N · faceSize / fullResolutionFaceSize (so the quality ladder works alike).
enum class DomePath { CubeFaces, Direct };

class FrameRenderer {
public:
    FrameRenderer();

    void setDomePath(DomePath path) { m_domePath = path; }
    DomePath domePath() const { return m_domePath; }

    // A size² domemaster from cube faces of faceSize (only the texels the dome samples).
    void renderDome(const render::RenderScene& scene, const render::RenderCamera& camera,
                    const fisheye::DomemasterSpec& dome, int faceSize,
                    const render::MarchSettings& settings);
    // A perspective image from the camera (vertical field of view in degrees).
    void renderPerspective(const render::RenderScene& scene, const render::RenderCamera& camera,
                           double fovYDegrees, int width, int height,
                           const render::MarchSettings& settings);

    // Progressive refinement (docs/preview.md "Adaptive quality"): the same frames as
    // renderDome / renderPerspective, rendered a tile at a time by refine(), so that the window
    // stays responsive. texture() keeps the previous frame until the last tile is done. `scene`
    // must stay alive and unchanged until the refinement completes or is abandoned (the preview
    // abandons it whenever it prepares another frame). Tiles are tileSize² pixels of a cube face
    // (or of the image), rendered with a margin where multires levels need neighbours, so that
    // the result is the blocking render's, pixel for pixel. renderDome and renderPerspective
    // abandon a refinement in progress.
    void beginDome(const render::RenderScene& scene, const render::RenderCamera& camera,
                   const fisheye::DomemasterSpec& dome, int faceSize,
                   const render::MarchSettings& settings, int tileSize = k_defaultTileSize);
    void beginPerspective(const render::RenderScene& scene, const render::RenderCamera& camera,
                          double fovYDegrees, int width, int height,
                          const render::MarchSettings& settings, int tileSize = k_defaultTileSize);
    // Renders tiles until `budgetSeconds` of wall time have passed (at least one tile); the call
    // after the last tile resamples the faces (a dome), the frame replaces texture() and this
    // returns true. Throws what the renderer throws (the refinement is abandoned then).
    bool refine(double budgetSeconds);
    void abandon() { m_job.reset(); }
    bool refining() const { return m_job != nullptr; }
    int tilesDone() const;
    int tileCount() const;
    static constexpr int k_defaultTileSize = 64;

    // Read the ray-caster's and the resampler's compute shaders from this source tree (hot
    // reload; render::GpuRenderer::setShaderSourceRoot, fisheye::GpuResampler's). Throws
    // gl::ShaderError when resample.comp does not compile; march.comp is compiled by the next
    // render, which throws then.
    void setShaderSourceRoot(const std::filesystem::path& root);

    // The last frame: an RGBA32F texture, scene-linear working space, premultiplied alpha
    // (alpha 0 outside the dome circle, 1 for perspective images), row 0 the top row.
    GLuint texture() const { return m_texture.id(); }
    int width() const { return m_width; }
    int height() const { return m_height; }
    image::Image readBack() const;  // channels R, G, B, A

private:
    struct Tile {
        int view;                   // index into Job::views
        image::PixelRect keep;      // the pixels this tile delivers
        image::PixelRect rendered;  // keep with the margin, inside the view's needed region
    };
    struct Job {
        const render::RenderScene* scene = nullptr;
        render::MarchSettings settings;   // the tiles' (no stars: drawn once per view)
        bool drawStars = false;           // the caller's settings.drawStars
        std::vector<render::View> views;  // cube faces (indexed by CubeFace) or one image
        std::vector<image::Image> images;
        std::vector<int> tilesLeft;  // per view
        std::vector<Tile> tiles;
        std::size_t next = 0;
        bool dome = false;    // cube faces to resample
        bool direct = false;  // one fisheye image (DomePath::Direct)
        fisheye::DomemasterSpec spec;
    };
    void planTiles(Job& job, const std::vector<image::PixelRect>& regions, int tileSize) const;
    void finishDome(const image::CubeMap& cube, const fisheye::DomemasterSpec& dome);
    // Direct: the fisheye image with the dome's rim alpha (premultiplied) into the texture.
    void finishDirect(const image::Image& img, const fisheye::DomemasterSpec& dome);
    // Direct: the domemaster at the size that faceSize asks for, and its view.
    static fisheye::DomemasterSpec directSpec(const fisheye::DomemasterSpec& dome, int faceSize);
    static render::View directView(const render::RenderCamera& camera, const fisheye::DomemasterSpec& spec);
    void finishPerspective(const image::Image& img);
    void ensureTexture(int width, int height);
    std::unique_ptr<Job> m_job;
    DomePath m_domePath = DomePath::CubeFaces;
    render::GpuRenderer m_renderer;
    fisheye::GpuResampler m_resampler;
    gl::Texture m_texture;
    gl::Buffer m_pixels;
    std::size_t m_pixelBytes = 0;
    int m_width = 0, m_height = 0;
};

}  // namespace dustdome::preview
