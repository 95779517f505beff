#pragma once
// A shader source file embedded into the binary at build time (cmake/EmbedShaders.cmake).
#include <span>
#include <string_view>

namespace dustdome::gl {

struct EmbeddedShader {
    const char* name;         // relative to its shader folder; what #include "..." names
    const char* path;         // relative to the project root; what error messages print
    std::string_view source;  // the file's bytes
};

}  // namespace dustdome::gl

namespace dustdome::gl_shaders {
// The shaders of core/gl/shaders (gl/smoke.comp and the shared common/*.glsl).
std::span<const gl::EmbeddedShader> embeddedShaders();
}  // namespace dustdome::gl_shaders
