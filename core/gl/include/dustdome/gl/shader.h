#pragma once
// GLSL as source files: embedded at build time, assembled at run time with an #include
// mechanism and #line directives, so that a compile error names the original file and line:
// "core/render/shaders/march.comp:42: error: ...".
#include "dustdome/base/error.h"
#include "dustdome/gl/embedded_shader.h"

#include <epoxy/gl.h>

#include <filesystem>
#include <span>
#include <string>
#include <utility>
#include <vector>

namespace dustdome::gl {

// A shader that failed to compile or link; what() lists "file:line: message" lines.
class ShaderError : public Error {
public:
    using Error::Error;
};

// Source assembled for the GL: the text, and which file each GLSL source-string number names.
struct AssembledShader {
    std::string text;
    std::vector<std::string> files;  // index: the source-string number used in #line
};

using ShaderDefines = std::vector<std::pair<std::string, std::string>>;
// Include names that resolve to another file of the library: {"render/rays.glsl",
// "fisheye/domemaster_rays.glsl"} makes `#include "render/rays.glsl"` paste the second. How a
// caller hands a shader a function it does not know (the ray-caster's ray generators,
// render/view.h).
using ShaderAliases = std::vector<std::pair<std::string, std::string>>;

class ShaderLibrary {
public:
    explicit ShaderLibrary(std::vector<std::span<const EmbeddedShader>> sets);

    // Read shader files from this source tree instead of the embedded copies (hot reload in the
    // preview): a file is read from root / its project-relative path.
    void setSourceRoot(std::filesystem::path root) { m_sourceRoot = std::move(root); }
    // Another set of files, searched after the others (nothing when it is there already).
    void addSet(std::span<const EmbeddedShader> set);

    // The root file must start with #version; defines are inserted after it. Each file is
    // included at most once (like #pragma once). Throws ShaderError for a missing include.
    AssembledShader assemble(std::string_view name, const ShaderDefines& defines = {},
                             const ShaderAliases& aliases = {}) const;

private:
    const EmbeddedShader* find(std::string_view name) const;
    std::string load(const EmbeddedShader& s) const;
    void append(const EmbeddedShader& s, AssembledShader& out, std::vector<std::string>& seen,
                const ShaderDefines* defines, const ShaderAliases& aliases, int depth) const;

    std::vector<std::span<const EmbeddedShader>> m_sets;
    std::filesystem::path m_sourceRoot;
};

// Rewrites a GL info log into "file:line: message" lines, understanding Mesa's "0:12(5): ",
// NVIDIA's "0(12) : " and the "ERROR: 0:12: " form. Lines it cannot parse are kept as they are.
std::string translateShaderLog(std::string_view log, const std::vector<std::string>& files);

// A linked compute program. Owns the GL object; needs a current context.
class ComputeProgram {
public:
    ComputeProgram(const ShaderLibrary& library, std::string_view name,
                   const ShaderDefines& defines = {}, const ShaderAliases& aliases = {});
    ~ComputeProgram();
    ComputeProgram(ComputeProgram&& o) noexcept : m_program(std::exchange(o.m_program, 0)) {}
    ComputeProgram& operator=(ComputeProgram&& o) noexcept;
    ComputeProgram(const ComputeProgram&) = delete;
    ComputeProgram& operator=(const ComputeProgram&) = delete;

    GLuint id() const { return m_program; }
    void use() const { glUseProgram(m_program); }
    // The location of a uniform, or -1 if the compiler removed it.
    GLint uniform(const char* name) const { return glGetUniformLocation(m_program, name); }

private:
    GLuint m_program = 0;
};

}  // namespace dustdome::gl
