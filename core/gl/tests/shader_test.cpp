#include "dustdome/gl/context.h"
#include "dustdome/gl/shader.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

namespace dustdome::gl_test_shaders {
std::span<const EmbeddedFile> embeddedFiles();
}

using namespace dustdome;
using namespace dustdome::gl;
namespace fs = std::filesystem;

namespace {
ShaderLibrary testLibrary() {
    return ShaderLibrary({gl_shaders::embeddedFiles(), gl_test_shaders::embeddedFiles()});
}

std::string compileError(const ShaderLibrary& lib, const char* name) {
    try {
        ComputeProgram p(lib, name);
    } catch (const ShaderError& e) {
        return e.what();
    }
    return "";
}
}  // namespace

TEST(ShaderAssembly, IncludesOnceWithLineDirectives) {
    const AssembledShader s = testLibrary().assemble("broken_include.comp", {{"STEPS", "4"}});
    EXPECT_EQ(s.files, (std::vector<std::string>{"core/gl/tests/shaders/broken_include.comp",
                                                 "core/gl/shaders/common/constants.glsl",
                                                 "core/gl/tests/shaders/common/helper_with_error.glsl"}));
    EXPECT_EQ(s.text.rfind("#version 450\n#define STEPS 4\n#line 2 0\n", 0), 0u) << s.text;
    // constants.glsl is included twice (directly and by the helper) but pasted once.
    std::size_t n = 0;
    for (std::size_t p = 0; (p = s.text.find("const float PI", p)) != std::string::npos; ++p) ++n;
    EXPECT_EQ(n, 1u);
    EXPECT_NE(s.text.find("#line 1 2\n"), std::string::npos);
    EXPECT_NE(s.text.find("#line 4 0\n"), std::string::npos) << s.text;
}

TEST(ShaderAssembly, MissingIncludeAndVersionAreErrors) {
    const EmbeddedShader files[] = {
        {"a.comp", "x/a.comp", "#version 450\n\n#include \"nope.glsl\"\n"},
        {"b.comp", "x/b.comp", "void main() {}\n"},
    };
    const ShaderLibrary lib({files});
    try {
        lib.assemble("a.comp");
        FAIL();
    } catch (const ShaderError& e) {
        EXPECT_STREQ(e.what(), "x/a.comp:3: error: cannot find included shader \"nope.glsl\"");
    }
    try {
        lib.assemble("b.comp");
        FAIL();
    } catch (const ShaderError& e) {
        EXPECT_STREQ(e.what(), "x/b.comp:1: error: the first line must be #version");
    }
    EXPECT_THROW(lib.assemble("c.comp"), ShaderError);
}

TEST(ShaderAssembly, AnAliasPastesAnotherFileAndAnAddedSetIsSearched) {
    // How the ray-caster receives a projection it does not know (render/view.h RayGenerator).
    const EmbeddedShader core[] = {
        {"main.comp", "x/main.comp", "#version 450\n#include \"rays.glsl\"\nvoid main() {}\n"},
        {"rays.glsl", "x/rays.glsl", "// linear\n"},
    };
    const EmbeddedShader other[] = {{"fish/rays.glsl", "y/fish/rays.glsl", "// fisheye\n"}};
    ShaderLibrary lib({core});
    EXPECT_NE(lib.assemble("main.comp").text.find("// linear"), std::string::npos);
    EXPECT_THROW(lib.assemble("main.comp", {}, {{"rays.glsl", "fish/rays.glsl"}}), ShaderError);
    lib.addSet(other);
    lib.addSet(other);  // once
    const AssembledShader s = lib.assemble("main.comp", {}, {{"rays.glsl", "fish/rays.glsl"}});
    EXPECT_NE(s.text.find("// fisheye"), std::string::npos);
    EXPECT_EQ(s.text.find("// linear"), std::string::npos);
    EXPECT_EQ(s.files, (std::vector<std::string>{"x/main.comp", "y/fish/rays.glsl"}));
}

TEST(ShaderLog, TranslatesEveryDriverFormat) {
    const std::vector<std::string> files = {"core/a.comp", "core/b.glsl"};
    EXPECT_EQ(translateShaderLog("0:12(5): error: `x' undeclared\n", files),
              "core/a.comp:12: error: `x' undeclared");
    EXPECT_EQ(translateShaderLog("1(7) : error C1008: undefined variable \"y\"", files),
              "core/b.glsl:7: error C1008: undefined variable \"y\"");
    EXPECT_EQ(translateShaderLog("ERROR: 1:3: 'z' : undeclared identifier", files),
              "core/b.glsl:3: error: 'z' : undeclared identifier");
    EXPECT_EQ(translateShaderLog("9:1(1): warning: w", files), "<source 9>:1: warning: w");
    EXPECT_EQ(translateShaderLog("linker says no", files), "linker says no");
}

TEST(ShaderCompile, ErrorNamesTheCompFileAndLine) {
    auto ctx = HeadlessContext::create();
    const std::string msg = compileError(testLibrary(), "broken.comp");
    EXPECT_NE(msg.find("core/gl/tests/shaders/broken.comp:7: error:"), std::string::npos) << msg;
    EXPECT_NE(msg.find("undeclared_name"), std::string::npos) << msg;
}

TEST(ShaderCompile, ErrorInAnIncludedFileNamesThatFile) {
    auto ctx = HeadlessContext::create();
    const std::string msg = compileError(testLibrary(), "broken_include.comp");
    EXPECT_NE(msg.find("core/gl/tests/shaders/common/helper_with_error.glsl:4: error:"), std::string::npos) << msg;
    EXPECT_NE(msg.find("core/gl/tests/shaders/broken_include.comp:8: error:"), std::string::npos) << msg;
}

TEST(ShaderCompile, SourceRootReadsEditedFilesFromDisk) {
    // The preview's hot reload: the same shader names, read from a source tree on disk.
    const fs::path root = fs::temp_directory_path() / "dustdome-shader-root";
    fs::remove_all(root);
    fs::create_directories(root / "core/gl/shaders/gl");
    fs::create_directories(root / "core/gl/shaders/common");
    fs::copy_file(fs::path(DUSTDOME_SOURCE_DIR) / "core/gl/shaders/common/constants.glsl",
                  root / "core/gl/shaders/common/constants.glsl");
    std::ofstream(root / "core/gl/shaders/gl/smoke.comp")
        << "#version 450\n#include \"common/constants.glsl\"\nlayout(local_size_x = 1) in;\n"
           "void main() { float a = PI + edited_error; }\n";
    ShaderLibrary lib({gl_shaders::embeddedFiles()});
    lib.setSourceRoot(root);
    auto ctx = HeadlessContext::create();
    const std::string msg = compileError(lib, "gl/smoke.comp");
    EXPECT_NE(msg.find("core/gl/shaders/gl/smoke.comp:4: error:"), std::string::npos) << msg;
    EXPECT_NE(msg.find("edited_error"), std::string::npos) << msg;
    fs::remove_all(root);
}
