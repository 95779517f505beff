// The GL smoke test: a compute shader runs on the headless context and its numbers are checked,
// so CI proves the GPU path works on llvmpipe.
#include "dustdome/gl/buffer.h"
#include "dustdome/gl/context.h"
#include "dustdome/gl/shader.h"

#include <gtest/gtest.h>

#include <glm/vec4.hpp>

#include <cmath>
#include <optional>
#include <string>
#include <vector>
#include <cstdlib>
#include <numbers>

using namespace dustdome;
using namespace dustdome::gl;

TEST(HeadlessContext, GivesOpenGL45Core) {
    auto ctx = HeadlessContext::create();
    const ContextInfo& info = ctx->info();
    EXPECT_FALSE(info.renderer.empty());
    GLint major = 0, minor = 0, mask = 0;
    glGetIntegerv(GL_MAJOR_VERSION, &major);
    glGetIntegerv(GL_MINOR_VERSION, &minor);
    glGetIntegerv(GL_CONTEXT_PROFILE_MASK, &mask);
    EXPECT_GE(major * 10 + minor, 45) << info.version;
    EXPECT_TRUE(mask & GL_CONTEXT_CORE_PROFILE_BIT) << info.version;
    GLint invocations = 0;
    glGetIntegerv(GL_MAX_COMPUTE_WORK_GROUP_INVOCATIONS, &invocations);
    EXPECT_GE(invocations, 1024);  // the GL 4.5 minimum for compute shaders
}

TEST(HeadlessContext, ForcingAnUnknownPlatformIsAClearError) {
    setenv("DUSTDOME_EGL_PLATFORM", "wayland", 1);
    try {
        HeadlessContext::create();
        FAIL() << "expected an error";
    } catch (const Error& e) {
        EXPECT_STREQ(e.what(), "DUSTDOME_EGL_PLATFORM='wayland' is not one of device, surfaceless, default");
    }
    unsetenv("DUSTDOME_EGL_PLATFORM");
}

TEST(HeadlessContext, SurfacelessPlatformWorksWhenForced) {
    // Every development and CI machine here is GPU-less: Mesa's surfaceless platform must work.
    setenv("DUSTDOME_EGL_PLATFORM", "surfaceless", 1);
    auto ctx = HeadlessContext::create();
    unsetenv("DUSTDOME_EGL_PLATFORM");
    EXPECT_NE(ctx->info().platform.find("surfaceless"), std::string::npos);
}

TEST(EglDeviceChoice, TheDeviceCudaNumbersZeroComesFirstWhenCudaVisibleDevicesIsSet) {
    // Stubbed device lists (issue 17 item 7): four GPUs as a Slurm node shows them, CUDA seeing
    // only physical GPU 2 (CUDA_VISIBLE_DEVICES=2), which EGL_NV_device_cuda then numbers 0;
    // llvmpipe as a software device is never among the hardware devices.
    const std::vector<EglDeviceFacts> node = {{false, std::nullopt}, {false, std::nullopt}, {false, 0},
                                              {false, std::nullopt}, {true, std::nullopt}};
    std::string why;
    EXPECT_EQ(eglDeviceOrder(node, "2", &why), (std::vector<int>{2, 0, 1, 3}));
    EXPECT_EQ(why, "EGL device 2 of 5: CUDA device 0, the first of CUDA_VISIBLE_DEVICES=2");
    // Two visible, in the list's order: CUDA numbers the first one 0.
    const std::vector<EglDeviceFacts> two = {{false, 1}, {false, 0}};
    EXPECT_EQ(eglDeviceOrder(two, "3,1", &why), (std::vector<int>{1, 0}));
    // Without the variable: EGL's order, the first.
    EXPECT_EQ(eglDeviceOrder(node, nullptr, &why), (std::vector<int>{0, 1, 2, 3}));
    EXPECT_EQ(why, "EGL device 0 of 5: the first of 4 GPUs");
    EXPECT_EQ(eglDeviceOrder(node, "", &why), (std::vector<int>{0, 1, 2, 3}));
    // Set, but no device has a CUDA number (no NVIDIA driver): the first, saying so.
    const std::vector<EglDeviceFacts> mesa = {{false, std::nullopt}, {false, std::nullopt}};
    EXPECT_EQ(eglDeviceOrder(mesa, "0", &why), (std::vector<int>{0, 1}));
    EXPECT_EQ(why, "EGL device 0 of 2: the first (no device is CUDA device 0 of CUDA_VISIBLE_DEVICES=0)");
    // Only software devices: none to try here.
    EXPECT_TRUE(eglDeviceOrder({{true, std::nullopt}}, "0", &why).empty());
    EXPECT_TRUE(why.empty());
}

TEST(ComputeSmoke, ShaderResultsMatchTheCpu) {
    auto ctx = HeadlessContext::create();
    const ShaderLibrary library({gl_shaders::embeddedFiles()});
    ComputeProgram program(library, "gl/smoke.comp");

    constexpr unsigned count = 1000;  // not a multiple of the work-group size: tests the bound
    std::vector<float> inputs(count);
    for (unsigned i = 0; i < count; ++i) inputs[i] = 0.37f * float(i);
    const Buffer in = Buffer::withData<float>(inputs);
    const Buffer out = Buffer::ofSize((count + 64) * sizeof(glm::vec4));
    // Poison the tail so that writes past u_count would be seen.
    const std::vector<glm::vec4> poison(count + 64, glm::vec4(-7.0f));
    glNamedBufferSubData(out.id(), 0, GLsizeiptr(poison.size() * sizeof(glm::vec4)), poison.data());

    const float texels[16] = {0.5f, 1.5f, 2.5f, 3.5f};  // 4x2x2 R32F, only row 0 of slice 0 set
    Texture tex;
    {
        GLuint id = 0;
        glCreateTextures(GL_TEXTURE_3D, 1, &id);
        tex = Texture(id);
    }
    glTextureStorage3D(tex.id(), 1, GL_R32F, 4, 2, 2);
    glTextureSubImage3D(tex.id(), 0, 0, 0, 0, 4, 2, 2, GL_RED, GL_FLOAT, texels);
    glBindTextureUnit(0, tex.id());

    program.use();
    glUniform1ui(program.uniform("u_count"), count);
    glUniform1f(program.uniform("u_scale"), 2.0f);
    in.bindStorage(0);
    out.bindStorage(1);
    glDispatchCompute((count + 63) / 64, 1, 1);
    glMemoryBarrier(GL_BUFFER_UPDATE_BARRIER_BIT);
    ASSERT_EQ(glGetError(), GLenum(GL_NO_ERROR));

    const auto results = out.read<glm::vec4>(count + 64);
    for (unsigned i = 0; i < count; ++i) {
        const float x = inputs[i];
        ASSERT_EQ(results[i].x, 2.0f * x) << i;  // exact in binary floating point
        // GLSL sqrt is accurate to 3 ulp (GLSL 4.50 §4.7.1: inversesqrt 2 ulp, sqrt as 1/inversesqrt).
        ASSERT_NEAR(results[i].y, std::sqrt(x), 4 * std::numeric_limits<float>::epsilon() * std::sqrt(x) + 1e-30f) << i;
        ASSERT_NEAR(results[i].z, x, 4 * std::numeric_limits<float>::epsilon() * x) << i;
        ASSERT_EQ(results[i].w, texels[i % 4]) << i;
    }
    for (unsigned i = count; i < count + 64; ++i) ASSERT_EQ(results[i].x, -7.0f) << "wrote past the end at " << i;
}
