#include "dustdome/gl/context.h"

#include "dustdome/base/error.h"

#include <epoxy/egl.h>
#include <epoxy/gl.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <string_view>

namespace dustdome::gl {

struct HeadlessContext::Egl {
    EGLDisplay display = EGL_NO_DISPLAY;
    EGLContext context = EGL_NO_CONTEXT;
};

namespace {

std::string eglErrorName(EGLint e) {
    switch (e) {
        case EGL_SUCCESS: return "EGL_SUCCESS";
        case EGL_NOT_INITIALIZED: return "EGL_NOT_INITIALIZED";
        case EGL_BAD_ACCESS: return "EGL_BAD_ACCESS";
        case EGL_BAD_ALLOC: return "EGL_BAD_ALLOC";
        case EGL_BAD_ATTRIBUTE: return "EGL_BAD_ATTRIBUTE";
        case EGL_BAD_CONFIG: return "EGL_BAD_CONFIG";
        case EGL_BAD_CONTEXT: return "EGL_BAD_CONTEXT";
        case EGL_BAD_DISPLAY: return "EGL_BAD_DISPLAY";
        case EGL_BAD_MATCH: return "EGL_BAD_MATCH";
        case EGL_BAD_PARAMETER: return "EGL_BAD_PARAMETER";
        default: return "EGL error 0x" + std::to_string(e);
    }
}

bool hasExtension(const char* list, std::string_view ext) {
    if (!list) return false;
    std::string_view s(list);
    for (std::size_t pos = 0; pos < s.size();) {
        const std::size_t end = std::min(s.find(' ', pos), s.size());
        if (s.substr(pos, end - pos) == ext) return true;
        pos = end + 1;
    }
    return false;
}

// One way of getting a display; what it failed with goes into the error message.
struct Attempt {
    std::string platform;
    EGLDisplay display = EGL_NO_DISPLAY;
    std::string failure;
    std::string choice;  // why this device was tried first (ContextInfo::deviceChoice)
};

// Tries to initialise display and create a current GL 4.5 core context on it.
bool tryContext(EGLDisplay display, HeadlessContext::Egl& egl, std::string& failure) {
    EGLint major = 0, minor = 0;
    if (!eglInitialize(display, &major, &minor)) {
        failure = "eglInitialize failed (" + eglErrorName(eglGetError()) + ")";
        return false;
    }
    const char* exts = eglQueryString(display, EGL_EXTENSIONS);
    if (!hasExtension(exts, "EGL_KHR_surfaceless_context")) {
        failure = "the display lacks EGL_KHR_surfaceless_context";
        eglTerminate(display);
        return false;
    }
    if (!eglBindAPI(EGL_OPENGL_API)) {
        failure = "eglBindAPI(EGL_OPENGL_API) failed (" + eglErrorName(eglGetError()) + ")";
        eglTerminate(display);
        return false;
    }
    EGLConfig config = EGL_NO_CONFIG_KHR;
    if (!hasExtension(exts, "EGL_KHR_no_config_context")) {
        const EGLint want[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_SURFACE_TYPE,
                               EGL_PBUFFER_BIT, EGL_NONE};
        EGLint n = 0;
        if (!eglChooseConfig(display, want, &config, 1, &n) || n < 1) {
            failure = "no EGL config renders OpenGL (" + eglErrorName(eglGetError()) + ")";
            eglTerminate(display);
            return false;
        }
    }
    const EGLint attribs[] = {EGL_CONTEXT_MAJOR_VERSION, 4, EGL_CONTEXT_MINOR_VERSION, 5,
                              EGL_CONTEXT_OPENGL_PROFILE_MASK,
                              EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT, EGL_NONE};
    EGLContext ctx = eglCreateContext(display, config, EGL_NO_CONTEXT, attribs);
    if (ctx == EGL_NO_CONTEXT) {
        failure = "eglCreateContext for OpenGL 4.5 core failed (" + eglErrorName(eglGetError()) + ")";
        eglTerminate(display);
        return false;
    }
    if (!eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, ctx)) {
        failure = "eglMakeCurrent failed (" + eglErrorName(eglGetError()) + ")";
        eglDestroyContext(display, ctx);
        eglTerminate(display);
        return false;
    }
    egl.display = display;
    egl.context = ctx;
    return true;
}

void release(HeadlessContext::Egl& egl) {
    if (egl.display == EGL_NO_DISPLAY) return;
    eglMakeCurrent(egl.display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    if (egl.context != EGL_NO_CONTEXT) eglDestroyContext(egl.display, egl.context);
    eglTerminate(egl.display);
    egl = {};
}

std::string str(const GLubyte* s) { return s ? reinterpret_cast<const char*>(s) : ""; }

}  // namespace

std::vector<int> eglDeviceOrder(const std::vector<EglDeviceFacts>& devices,
                                const char* cudaVisibleDevices, std::string* why) {
    std::vector<int> order;
    for (int i = 0; i < int(devices.size()); ++i)
        if (!devices[std::size_t(i)].software) order.push_back(i);
    const int count = int(order.size());
    auto describe = [&](int device, const std::string& reason) {
        if (why)
            *why = "EGL device " + std::to_string(device) + " of " + std::to_string(devices.size()) +
                   (reason.empty() ? "" : ": " + reason);
    };
    if (order.empty()) {
        if (why) why->clear();
        return order;
    }
    if (cudaVisibleDevices && *cudaVisibleDevices) {
        // CUDA numbers the visible devices from 0 in the order of the list, and
        // EGL_CUDA_DEVICE_NV gives a device's CUDA number in this process (NVIDIA's
        // EGL_NV_device_cuda): the first of the list is the device numbered 0.
        const auto it = std::find_if(order.begin(), order.end(), [&](int i) {
            return devices[std::size_t(i)].cudaDevice == 0;
        });
        if (it != order.end()) {
            const int chosen = *it;
            order.erase(it);
            order.insert(order.begin(), chosen);
            describe(chosen, "CUDA device 0, the first of CUDA_VISIBLE_DEVICES=" +
                                 std::string(cudaVisibleDevices));
            return order;
        }
        describe(order.front(), "the first (no device is CUDA device 0 of CUDA_VISIBLE_DEVICES=" +
                                    std::string(cudaVisibleDevices) + ")");
        return order;
    }
    describe(order.front(), count > 1 ? "the first of " + std::to_string(count) + " GPUs" : "");
    return order;
}

std::unique_ptr<HeadlessContext> HeadlessContext::create() {
    const char* forced = std::getenv("DUSTDOME_EGL_PLATFORM");
    const std::string want = forced ? forced : "";
    if (!want.empty() && want != "device" && want != "surfaceless" && want != "default")
        throw Error("DUSTDOME_EGL_PLATFORM='" + want +
                    "' is not one of device, surfaceless, default");

    std::vector<Attempt> attempts;
    const char* clientExts = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
    const bool platformBase = hasExtension(clientExts, "EGL_EXT_platform_base");

    // Hardware devices first (NVIDIA's EGL device platform), then Mesa's surfaceless platform
    // (llvmpipe when there is no GPU), then software devices, then the default display.
    std::vector<Attempt> software;
    if (want.empty() || want == "device") {
        Attempt a{"device", EGL_NO_DISPLAY, {}};
        if (!platformBase || !hasExtension(clientExts, "EGL_EXT_device_enumeration")) {
            a.failure = "EGL_EXT_platform_device / EGL_EXT_device_enumeration not supported";
            attempts.push_back(a);
        } else {
            EGLDeviceEXT devices[16];
            EGLint count = 0;
            if (!eglQueryDevicesEXT(16, devices, &count) || count == 0) {
                a.failure = "no EGL devices";
                attempts.push_back(a);
            }
            std::vector<EglDeviceFacts> facts(std::size_t(std::max(count, 0)));
            for (EGLint i = 0; i < count; ++i) {
                const char* devExts = eglQueryDeviceStringEXT(devices[i], EGL_EXTENSIONS);
                EglDeviceFacts& f = facts[std::size_t(i)];
                f.software = hasExtension(devExts, "EGL_MESA_device_software");
                EGLAttrib cuda = 0;
                if (hasExtension(devExts, "EGL_NV_device_cuda") &&
                    eglQueryDeviceAttribEXT(devices[i], EGL_CUDA_DEVICE_NV, &cuda))
                    f.cudaDevice = int(cuda);
                if (f.software) {
                    Attempt d{"device " + std::to_string(i) + " (software)", EGL_NO_DISPLAY, {}};
                    d.display = eglGetPlatformDisplayEXT(EGL_PLATFORM_DEVICE_EXT, devices[i], nullptr);
                    software.push_back(d);
                }
            }
            std::string why;
            const std::vector<int> order = eglDeviceOrder(facts, std::getenv("CUDA_VISIBLE_DEVICES"), &why);
            for (const int i : order) {
                Attempt d{"device " + std::to_string(i), EGL_NO_DISPLAY, {}};
                d.display = eglGetPlatformDisplayEXT(EGL_PLATFORM_DEVICE_EXT, devices[i], nullptr);
                d.choice = i == order.front()
                               ? why
                               : "EGL device " + std::to_string(i) + " of " + std::to_string(count) +
                                     ", after the one preferred (" + why + ") failed";
                attempts.push_back(d);
            }
        }
    }
    if (want.empty() || want == "surfaceless") {
        Attempt a{"surfaceless (EGL_MESA_platform_surfaceless)", EGL_NO_DISPLAY, {}};
        if (platformBase && hasExtension(clientExts, "EGL_MESA_platform_surfaceless"))
            a.display = eglGetPlatformDisplayEXT(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
        else
            a.failure = "EGL_MESA_platform_surfaceless not supported";
        attempts.push_back(a);
    }
    attempts.insert(attempts.end(), software.begin(), software.end());
    if (want.empty() || want == "default")
        attempts.push_back({"default display", eglGetDisplay(EGL_DEFAULT_DISPLAY), {}});

    std::unique_ptr<HeadlessContext> ctx(new HeadlessContext);
    ctx->m_egl = std::make_unique<Egl>();
    for (Attempt& a : attempts) {
        if (!a.failure.empty()) continue;
        if (a.display == EGL_NO_DISPLAY) {
            a.failure = "no display (" + eglErrorName(eglGetError()) + ")";
            continue;
        }
        if (!tryContext(a.display, *ctx->m_egl, a.failure)) continue;
        GLint major = 0, minor = 0;
        glGetIntegerv(GL_MAJOR_VERSION, &major);
        glGetIntegerv(GL_MINOR_VERSION, &minor);
        if (major * 10 + minor < 45) {
            a.failure = "got OpenGL " + std::to_string(major) + "." + std::to_string(minor) +
                        ", need 4.5 core";
            release(*ctx->m_egl);
            continue;
        }
        ContextInfo& info = ctx->m_info;
        info.platform = a.platform;
        info.deviceChoice = a.choice;
        info.eglVendor = eglQueryString(a.display, EGL_VENDOR);
        info.eglVersion = eglQueryString(a.display, EGL_VERSION);
        info.vendor = str(glGetString(GL_VENDOR));
        info.renderer = str(glGetString(GL_RENDERER));
        info.version = str(glGetString(GL_VERSION));
        info.glslVersion = str(glGetString(GL_SHADING_LANGUAGE_VERSION));
        info.software = info.renderer.find("llvmpipe") != std::string::npos ||
                        info.renderer.find("softpipe") != std::string::npos ||
                        info.renderer.find("SwiftShader") != std::string::npos;
        return ctx;
    }
    std::string msg = "cannot create a headless OpenGL 4.5 core context through EGL. Tried:";
    if (attempts.empty()) msg += "\n  nothing (DUSTDOME_EGL_PLATFORM=" + want + ")";
    for (const Attempt& a : attempts) msg += "\n  " + a.platform + ": " + a.failure;
    msg += "\nOn a machine without a GPU, install Mesa (libegl-mesa0, libgl1-mesa-dri) for llvmpipe.";
    throw Error(msg);
}

HeadlessContext::~HeadlessContext() {
    if (m_egl) release(*m_egl);
}

void HeadlessContext::makeCurrent() {
    if (!eglMakeCurrent(m_egl->display, EGL_NO_SURFACE, EGL_NO_SURFACE, m_egl->context))
        throw Error("eglMakeCurrent failed (" + eglErrorName(eglGetError()) + ")");
}

}  // namespace dustdome::gl
