#pragma once
// A headless OpenGL 4.5 core context through EGL, with no window and no display server:
// the EGL device platform (EGL_EXT_platform_device) on machines with a GPU driver such as
// NVIDIA's, and Mesa's surfaceless platform (EGL_MESA_platform_surfaceless, llvmpipe) where
// there is none. $DUSTDOME_EGL_PLATFORM=device|surfaceless|default forces one.
#include <memory>
#include <string>
#include <vector>

namespace dustdome::gl {

struct ContextInfo {
    std::string platform;  // which EGL platform gave the context
    std::string eglVendor;
    std::string eglVersion;
    std::string vendor;    // GL_VENDOR
    std::string renderer;  // GL_RENDERER, e.g. "llvmpipe (LLVM 15.0.6, 256 bits)"
    std::string version;   // GL_VERSION
    std::string glslVersion;
    bool software = false;  // llvmpipe or another CPU rasterizer
};

class HeadlessContext {
public:
    // Creates the context and makes it current on the calling thread. Throws dustdome::Error
    // listing every platform tried and why each failed.
    static std::unique_ptr<HeadlessContext> create();
    ~HeadlessContext();
    HeadlessContext(const HeadlessContext&) = delete;
    HeadlessContext& operator=(const HeadlessContext&) = delete;

    const ContextInfo& info() const { return m_info; }
    void makeCurrent();

    struct Egl;  // the EGL handles, defined in context.cpp

private:
    HeadlessContext() = default;
    std::unique_ptr<Egl> m_egl;
    ContextInfo m_info;
};

}  // namespace dustdome::gl
