#include "dustdome/fisheye/gpu_resample.h"

#include "dustdome/base/check.h"
#include "dustdome/base/error.h"
#include "dustdome/gl/embedded_shader.h"
#include "dustdome/render/gpu_renderer.h"

#include <numbers>
#include <vector>

namespace dustdome::fisheye_shaders {
std::span<const EmbeddedFile> embeddedFiles();  // fisheye/shaders, embedded by CMake
}

namespace dustdome::fisheye {

gl::Texture makeCubeTexture(int size) {
    DD_CHECK(size > 0);
    GLuint id = 0;
    glCreateTextures(GL_TEXTURE_CUBE_MAP, 1, &id);
    gl::Texture tex(id);
    glTextureStorage2D(id, 1, GL_RGBA32F, size, size);
    glClearTexImage(id, 0, GL_RGBA, GL_FLOAT, nullptr);  // zero (GL 4.5 §8.21)
    glTextureParameteri(id, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    glTextureParameteri(id, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTextureParameteri(id, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTextureParameteri(id, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    glTextureParameteri(id, GL_TEXTURE_WRAP_R, GL_CLAMP_TO_EDGE);
    return tex;
}

gl::Texture uploadCubeMap(const CubeMap& cube) {
    DD_CHECK(cube.size > 0 && cube.faces[0].channelCount() >= 3);
    gl::Texture tex = makeCubeTexture(cube.size);
    for (CubeFace f : k_cubeFaces) {
        const image::Image& img = cube.face(f);
        DD_CHECK(img.width == cube.size && img.height == cube.size &&
                 img.channelCount() == cube.faces[0].channelCount());
        // DSA addresses cube faces as layers: layer k is GL_TEXTURE_CUBE_MAP_POSITIVE_X + k
        // (GL 4.5 §8.6, Table 8.27), and CubeFace follows that order.
        render::writeImageRect(tex.id(), int(f), img, {0, 0, cube.size, cube.size});
    }
    return tex;
}

GpuResampler::GpuResampler()
    : m_library({gl_shaders::embeddedFiles(), fisheye_shaders::embeddedFiles()}),
      m_program(m_library, "fisheye/resample.comp") {
    findUniforms();
}

void GpuResampler::setShaderSourceRoot(const std::filesystem::path& root) {
    m_library.setSourceRoot(root);
    m_program = gl::ComputeProgram(m_library, "fisheye/resample.comp");  // throws before the move
    findUniforms();
}

void GpuResampler::findUniforms() {
    m_size = m_program.uniform("u_size");
    m_halfFov = m_program.uniform("u_halfFovRadians");
    m_feather = m_program.uniform("u_rimFeather");
    m_supersample = m_program.uniform("u_supersample");
}

void GpuResampler::dispatch(GLuint cubeTexture, const DomemasterSpec& spec,
                            const ResampleOptions& options, const gl::Buffer& out) const {
    spec.validate();
    if (options.supersample < 1 || options.supersample > 16)
        throw Error("supersample must be in [1, 16] (got " + std::to_string(options.supersample) +
                    ")");
    glEnable(GL_TEXTURE_CUBE_MAP_SEAMLESS);
    m_program.use();
    glUniform1i(m_size, spec.size);
    glUniform1f(m_halfFov, float(0.5 * spec.fovDegrees * std::numbers::pi / 180.0));
    glUniform1f(m_feather, float(spec.rimFeather));
    glUniform1i(m_supersample, options.supersample);
    glBindTextureUnit(0, cubeTexture);
    out.bindStorage(1);
    const GLuint groups = GLuint((spec.size + 7) / 8);  // local size 8 x 8 (resample.comp)
    glDispatchCompute(groups, groups, 1);
    glMemoryBarrier(GL_BUFFER_UPDATE_BARRIER_BIT | GL_SHADER_STORAGE_BARRIER_BIT);
}

image::Image GpuResampler::resample(GLuint cubeTexture, const DomemasterSpec& spec,
                                    const ResampleOptions& options) const {
    spec.validate();
    const std::size_t count = std::size_t(spec.size) * std::size_t(spec.size) * 4;
    const gl::Buffer out = gl::Buffer::ofSize(count * sizeof(float));
    dispatch(cubeTexture, spec, options, out);
    image::Image img(spec.size, spec.size, {"R", "G", "B", "A"});
    glGetNamedBufferSubData(out.id(), 0, GLsizeiptr(count * sizeof(float)), img.pixels.data());
    if (const GLenum e = glGetError(); e != GL_NO_ERROR)
        throw Error("GL error " + std::to_string(e) + " while resampling a " +
                    std::to_string(spec.size) + " px domemaster on the GPU");
    return img;
}

}  // namespace dustdome::fisheye
