#pragma once
// Cube map to domemaster on the GPU: the fast path, checked against the CPU reference
// (resample.h) by fisheye/tests/gpu_resample_test.cpp. Same mapping, rim feather and stratified
// supersampling; bilinear filtering is the GL's (seamless cube-map filtering), so results agree
// with the CPU to the texture unit's filtering precision, not bit for bit.
//
// The cube is in dome space (as for resampleToDomemaster): the dome tilt is applied when the
// faces are rendered (domeFromCamera), not here.
#include "dustdome/fisheye/cube.h"
#include "dustdome/fisheye/domemaster.h"
#include "dustdome/fisheye/resample.h"
#include "dustdome/gl/buffer.h"
#include "dustdome/gl/shader.h"

#include <epoxy/gl.h>

#include <filesystem>

namespace dustdome::fisheye {

// A GL_RGBA32F cube-map texture of size x size faces without mipmaps, zero, with linear filtering,
// clamped to the edge: what the resampler reads. The frame pipeline's ray-caster writes its
// faces into one (render::GpuRenderer::renderIntoCubeFace). Needs a current GL context.
gl::Texture makeCubeTexture(int size);

// Uploads a cube map into a makeCubeTexture: face k of the CubeMap to
// GL_TEXTURE_CUBE_MAP_POSITIVE_X + k, rows top row first (cube.h's t axis is GL's t), R, G, B
// from the first three channels and A from the fourth (1 when there are three)
// (render::writeImageRect).
gl::Texture uploadCubeMap(const CubeMap& cube);

class GpuResampler {
public:
    // Compiles fisheye/resample.comp; needs a current GL 4.5 context (gl::HeadlessContext).
    GpuResampler();

    // Resamples a cube-map texture (any filterable colour format: the one uploadCubeMap makes, or
    // the ray-caster's faces) into out, which receives spec.size² RGBA float pixels, row-major
    // top row first, premultiplied alpha. Enables GL_TEXTURE_CUBE_MAP_SEAMLESS. Asynchronous: no
    // wait for the GPU. Throws dustdome::Error for a bad spec or supersample count.
    void dispatch(GLuint cubeTexture, const DomemasterSpec& spec, const ResampleOptions& options,
                  const gl::Buffer& out) const;

    // dispatch() into a new buffer, then reads it back as an image (channels R, G, B, A).
    image::Image resample(GLuint cubeTexture, const DomemasterSpec& spec,
                          const ResampleOptions& options = {}) const;

    // Read resample.comp and its includes from this source tree (root / "fisheye/shaders/...")
    // instead of the embedded copies, and recompile now: shader development and the preview's
    // hot reload. An empty path returns to the embedded shaders. On a compile error this throws
    // gl::ShaderError and keeps the previous program (the new root stays set, so calling again
    // after fixing the file recompiles).
    void setShaderSourceRoot(const std::filesystem::path& root);

private:
    void findUniforms();
    gl::ShaderLibrary m_library;
    gl::ComputeProgram m_program;
    GLint m_size, m_halfFov, m_feather, m_supersample;
};

}  // namespace dustdome::fisheye
