#pragma once
// Shader source files embedded into the binary at build time (cmake/EmbedFiles.cmake).
#include "dustdome/base/embedded_file.h"

namespace dustdome::gl {
using EmbeddedShader = EmbeddedFile;
}  // namespace dustdome::gl

namespace dustdome::gl_shaders {
// The shaders of core/gl/shaders (gl/smoke.comp and the shared common/*.glsl).
std::span<const EmbeddedFile> embeddedFiles();
}  // namespace dustdome::gl_shaders
