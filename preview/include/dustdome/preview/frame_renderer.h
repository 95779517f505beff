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

#include <memory>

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

class FrameRenderer {
public:
    FrameRenderer();

    // A size² domemaster from cube faces of faceSize (only the texels the dome samples).
    void renderDome(const render::RenderScene& scene, const render::RenderCamera& camera,
                    const fisheye::DomemasterSpec& dome, int faceSize,
                    const render::MarchSettings& settings);
    // A perspective image from the camera (vertical field of view in degrees).
    void renderPerspective(const render::RenderScene& scene, const render::RenderCamera& camera,
                           double fovYDegrees, int width, int height,
                           const render::MarchSettings& settings);

    // The last frame: an RGBA32F texture, scene-linear working space, premultiplied alpha
    // (alpha 0 outside the dome circle, 1 for perspective images), row 0 the top row.
    GLuint texture() const { return m_texture.id(); }
    int width() const { return m_width; }
    int height() const { return m_height; }
    image::Image readBack() const;  // channels R, G, B, A

private:
    void ensureTexture(int width, int height);
    render::GpuRenderer m_renderer;
    fisheye::GpuResampler m_resampler;
    gl::Texture m_texture;
    gl::Buffer m_pixels;
    std::size_t m_pixelBytes = 0;
    int m_width = 0, m_height = 0;
};

}  // namespace dustdome::preview
