#include "dustdome/preview/frame_renderer.h"

#include "dustdome/fisheye/cube.h"
#include "dustdome/render/cube_render.h"

#include <glm/matrix.hpp>

#include <algorithm>

namespace dustdome::preview {

FrameQuality qualityLevel(int fullFaceSize, const render::MarchSettings& refined, int level) {
    FrameQuality q;
    q.march = refined;
    q.march.stepVoxels = refined.stepVoxels * double(1 << level);
    q.faceSize = std::max(16, fullFaceSize >> level);
    return q;
}

FrameRenderer::FrameRenderer() = default;

void FrameRenderer::ensureTexture(int width, int height) {
    if (m_texture.id() && width == m_width && height == m_height) return;
    GLuint id = 0;
    glCreateTextures(GL_TEXTURE_2D, 1, &id);
    glTextureStorage2D(id, 1, GL_RGBA32F, width, height);
    glTextureParameteri(id, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    glTextureParameteri(id, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTextureParameteri(id, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTextureParameteri(id, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    m_texture = gl::Texture(id);
    m_width = width;
    m_height = height;
}

void FrameRenderer::renderDome(const render::RenderScene& scene, const render::RenderCamera& camera,
                               const fisheye::DomemasterSpec& dome, int faceSize,
                               const render::MarchSettings& settings) {
    dome.validate();
    // As `dustdome still --view dome`: the cube is in dome space, turned by the tilt
    // (fisheye/domemaster.h: dome = domeFromCamera * camera).
    const glm::dmat3 cubeToCamera = glm::transpose(fisheye::domeFromCamera(dome));
    const image::CubeMap cube = render::renderCube(
        scene, camera, cubeToCamera, faceSize, fisheye::neededFaceRects(dome.fovDegrees, faceSize),
        settings, &m_renderer);
    const gl::Texture cubeTexture = fisheye::uploadCubeMap(cube);
    const std::size_t bytes = std::size_t(dome.size) * std::size_t(dome.size) * 4 * sizeof(float);
    if (bytes != m_pixelBytes) {
        m_pixels = gl::Buffer::ofSize(bytes, GL_DYNAMIC_COPY);
        m_pixelBytes = bytes;
    }
    m_resampler.dispatch(cubeTexture.id(), dome, fisheye::ResampleOptions{}, m_pixels);
    ensureTexture(dome.size, dome.size);
    // The resampler's buffer (row-major RGBA float, top row first) becomes the texture through
    // a pixel-unpack copy, without leaving the GPU.
    glMemoryBarrier(GL_PIXEL_BUFFER_BARRIER_BIT | GL_TEXTURE_UPDATE_BARRIER_BIT);
    glBindBuffer(GL_PIXEL_UNPACK_BUFFER, m_pixels.id());
    glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
    glTextureSubImage2D(m_texture.id(), 0, 0, 0, dome.size, dome.size, GL_RGBA, GL_FLOAT, nullptr);
    glBindBuffer(GL_PIXEL_UNPACK_BUFFER, 0);
}

void FrameRenderer::renderPerspective(const render::RenderScene& scene,
                                      const render::RenderCamera& camera, double fovYDegrees,
                                      int width, int height,
                                      const render::MarchSettings& settings) {
    const render::View view = render::perspectiveView(camera, fovYDegrees, width, height);
    const image::Image img = m_renderer.render(scene, view, settings);
    std::vector<float> rgba(std::size_t(width) * std::size_t(height) * 4, 1.0f);
    const std::size_t n = img.channelCount();
    for (std::size_t i = 0; i < std::size_t(width) * std::size_t(height); ++i)
        for (std::size_t c = 0; c < 3; ++c) rgba[4 * i + c] = img.pixels[n * i + c];
    ensureTexture(width, height);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
    glTextureSubImage2D(m_texture.id(), 0, 0, 0, width, height, GL_RGBA, GL_FLOAT, rgba.data());
}

image::Image FrameRenderer::readBack() const {
    image::Image img(m_width, m_height, {"R", "G", "B", "A"});
    glPixelStorei(GL_PACK_ALIGNMENT, 4);
    glGetTextureImage(m_texture.id(), 0, GL_RGBA, GL_FLOAT,
                      GLsizei(img.pixels.size() * sizeof(float)), img.pixels.data());
    return img;
}

}  // namespace dustdome::preview
