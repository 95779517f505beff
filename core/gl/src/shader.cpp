#include "dustdome/gl/shader.h"

#include "dustdome/base/atomic_file.h"
#include "dustdome/base/check.h"

#include <algorithm>
#include <cstring>
#include <regex>
#include <sstream>

namespace dustdome::gl {

ShaderLibrary::ShaderLibrary(std::vector<std::span<const EmbeddedShader>> sets)
    : m_sets(std::move(sets)) {}

void ShaderLibrary::addSet(std::span<const EmbeddedShader> set) {
    for (const auto& s : m_sets)
        if (s.data() == set.data() && s.size() == set.size()) return;
    m_sets.push_back(set);
}

const EmbeddedShader* ShaderLibrary::find(std::string_view name) const {
    for (const auto& set : m_sets)
        if (const EmbeddedShader* s = findEmbeddedFile(set, name)) return s;
    return nullptr;
}

std::string ShaderLibrary::load(const EmbeddedShader& s) const {
    if (m_sourceRoot.empty()) return std::string(s.source);
    return readFile(m_sourceRoot / s.path);
}

namespace {
// `#include "name"` with optional surrounding whitespace; anything else is left to the GL.
bool parseInclude(const std::string& line, std::string& name) {
    static const std::regex re(R"(^\s*#\s*include\s+"([^"]+)\"\s*(//.*)?$)");
    std::smatch m;
    if (!std::regex_match(line, m, re)) return false;
    name = m[1];
    return true;
}
bool isVersion(const std::string& line) {
    static const std::regex re(R"(^\s*#\s*version\b.*)");
    return std::regex_match(line, re);
}
}  // namespace

void ShaderLibrary::append(const EmbeddedShader& s, AssembledShader& out,
                           std::vector<std::string>& seen, const ShaderDefines* defines,
                           const ShaderAliases& aliases, int depth) const {
    if (depth > 32) throw ShaderError(std::string(s.path) + ": #include nested too deeply");
    const int id = int(out.files.size());
    out.files.push_back(s.path);
    seen.emplace_back(s.name);

    std::istringstream in(load(s));
    std::string line;
    int lineNo = 0;
    bool versionSeen = defines == nullptr;  // only the root file carries #version
    auto resume = [&](int next) {
        // GLSL 4.50 §3.3: after "#line L S" the next line is line L of source string S.
        out.text += "#line " + std::to_string(next) + " " + std::to_string(id) + "\n";
    };
    while (std::getline(in, line)) {
        ++lineNo;
        std::string included;
        if (!versionSeen && isVersion(line)) {
            versionSeen = true;
            out.text += line + "\n";
            for (const auto& [k, v] : *defines) out.text += "#define " + k + " " + v + "\n";
            resume(lineNo + 1);
        } else if (parseInclude(line, included)) {
            for (const auto& [from, to] : aliases)
                if (included == from) included = to;
            const EmbeddedShader* inc = find(included);
            if (!inc)
                throw ShaderError(std::string(s.path) + ":" + std::to_string(lineNo) +
                                  ": error: cannot find included shader \"" + included + "\"");
            if (std::find(seen.begin(), seen.end(), included) == seen.end()) {
                out.text += "#line 1 " + std::to_string(out.files.size()) + "\n";
                append(*inc, out, seen, nullptr, aliases, depth + 1);
            }
            resume(lineNo + 1);
        } else {
            out.text += line + "\n";
        }
    }
    if (!versionSeen)
        throw ShaderError(std::string(s.path) + ":1: error: the first line must be #version");
}

AssembledShader ShaderLibrary::assemble(std::string_view name, const ShaderDefines& defines,
                                        const ShaderAliases& aliases) const {
    const EmbeddedShader* s = find(name);
    if (!s) throw ShaderError("no shader named \"" + std::string(name) + "\" is embedded");
    AssembledShader out;
    std::vector<std::string> seen;
    append(*s, out, seen, &defines, aliases, 0);
    return out;
}

std::string translateShaderLog(std::string_view log, const std::vector<std::string>& files) {
    // Mesa: "0:12(5): error: ..."; NVIDIA: "0(12) : error C1008: ..."; others: "ERROR: 0:12: ...".
    static const std::regex mesa(R"(^\s*(\d+):(\d+)\((\d+)\):\s*(.*)$)");
    static const std::regex nvidia(R"(^\s*(\d+)\((\d+)\)\s*:\s*(.*)$)");
    static const std::regex generic(R"(^\s*(ERROR|WARNING):\s*(\d+):(\d+):\s*(.*)$)");
    auto fileName = [&](const std::string& id) {
        const std::size_t i = std::stoul(id);
        return i < files.size() ? files[i] : "<source " + id + ">";
    };
    std::istringstream in{std::string(log)};
    std::string line, out;
    while (std::getline(in, line)) {
        std::smatch m;
        if (std::regex_match(line, m, mesa))
            out += fileName(m[1]) + ":" + std::string(m[2]) + ": " + std::string(m[4]);
        else if (std::regex_match(line, m, nvidia))
            out += fileName(m[1]) + ":" + std::string(m[2]) + ": " + std::string(m[3]);
        else if (std::regex_match(line, m, generic)) {
            std::string kind = m[1] == "ERROR" ? "error" : "warning";
            out += fileName(m[2]) + ":" + std::string(m[3]) + ": " + kind + ": " + std::string(m[4]);
        } else if (!line.empty())
            out += line;
        else
            continue;
        out += "\n";
    }
    while (!out.empty() && out.back() == '\n') out.pop_back();
    return out;
}

namespace {
std::string infoLog(GLuint object, bool program) {
    GLint length = 0;
    program ? glGetProgramiv(object, GL_INFO_LOG_LENGTH, &length)
            : glGetShaderiv(object, GL_INFO_LOG_LENGTH, &length);
    std::string log(std::size_t(std::max(length, 1)), '\0');
    program ? glGetProgramInfoLog(object, length, nullptr, log.data())
            : glGetShaderInfoLog(object, length, nullptr, log.data());
    log.resize(std::strlen(log.c_str()));
    return log;
}
}  // namespace

ComputeProgram::ComputeProgram(const ShaderLibrary& library, std::string_view name,
                               const ShaderDefines& defines, const ShaderAliases& aliases) {
    const AssembledShader src = library.assemble(name, defines, aliases);
    const GLuint shader = glCreateShader(GL_COMPUTE_SHADER);
    const char* text = src.text.c_str();
    glShaderSource(shader, 1, &text, nullptr);
    glCompileShader(shader);
    GLint ok = 0;
    glGetShaderiv(shader, GL_COMPILE_STATUS, &ok);
    if (!ok) {
        const std::string log = translateShaderLog(infoLog(shader, false), src.files);
        glDeleteShader(shader);
        throw ShaderError("cannot compile " + src.files.front() + ":\n" + log);
    }
    m_program = glCreateProgram();
    glAttachShader(m_program, shader);
    glLinkProgram(m_program);
    glDeleteShader(shader);
    glGetProgramiv(m_program, GL_LINK_STATUS, &ok);
    if (!ok) {
        const std::string log = translateShaderLog(infoLog(m_program, true), src.files);
        glDeleteProgram(m_program);
        m_program = 0;
        throw ShaderError("cannot link " + src.files.front() + ":\n" + log);
    }
}

ComputeProgram::~ComputeProgram() {
    if (m_program) glDeleteProgram(m_program);
}

ComputeProgram& ComputeProgram::operator=(ComputeProgram&& o) noexcept {
    if (this != &o) {
        if (m_program) glDeleteProgram(m_program);
        m_program = std::exchange(o.m_program, 0);
    }
    return *this;
}

}  // namespace dustdome::gl
