#pragma once
// A headless OpenGL 4.5 core context through EGL, with no window and no display server:
// the EGL device platform (EGL_EXT_platform_device) on machines with a GPU driver such as
// NVIDIA's, and Mesa's surfaceless platform (EGL_MESA_platform_surfaceless, llvmpipe) where
// there is none. $DUSTDOME_EGL_PLATFORM=device|surfaceless|default forces one.
#include <memory>
#include <optional>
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
    // Which EGL device, and why, on the device platform ("EGL device 1 of 4: CUDA device 0, the
    // first of CUDA_VISIBLE_DEVICES=2"); empty on other platforms.
    std::string deviceChoice;
};

// What the context's choice of EGL device knows of one device (EGL_EXT_device_query).
struct EglDeviceFacts {
    bool software = false;          // EGL_MESA_device_software (llvmpipe as a device)
    std::optional<int> cudaDevice;  // EGL_CUDA_DEVICE_NV (EGL_NV_device_cuda), when it has one
};

// The order in which the context tries the hardware devices (software devices come after Mesa's
// surfaceless platform and are not in it). With CUDA_VISIBLE_DEVICES set (a Slurm task's or a
// container's GPUs), the device that CUDA numbers 0, the first of that list, comes first: the one
// this process was given. Otherwise, and when no device has a CUDA number 0, EGL's order: the
// first device. `why` (optional) says which came first and why, for ContextInfo::deviceChoice.
// This choice has never run on NVIDIA hardware (docs/rendering.md "GPU machines").
std::vector<int> eglDeviceOrder(const std::vector<EglDeviceFacts>& devices,
                                const char* cudaVisibleDevices, std::string* why = nullptr);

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
