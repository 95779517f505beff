#include "commands.h"

#include "dustdome/base/error.h"
#include "dustdome/base/version.h"
#include "dustdome/color/ocio.h"
#include "dustdome/gl/context.h"
#include "dustdome/image/exr.h"

#include <cstdio>
#include <thread>

namespace dustdome::tools {

namespace {
void printInfo() {
    std::printf("dustdome %s\n", std::string(versionString()).c_str());
    std::printf("threads: %u hardware, %d for EXR I/O\n", std::thread::hardware_concurrency(),
                image::exrThreadCount());
    std::printf("OpenEXR: %s\n", image::openExrVersion().c_str());
    std::printf("OpenColorIO: %s\n", color::ocioVersion().c_str());
    try {
        const color::ConfigDescription c = color::activeConfig();
        std::printf("OCIO config: %s%s%s%s (%d color spaces, %d displays)\n", c.source.c_str(),
                    c.path.empty() ? "" : " ", c.path.c_str(),
                    c.name.empty() ? "" : (" '" + c.name + "'").c_str(), c.colorSpaces, c.displays);
    } catch (const Error& e) {
        std::printf("OCIO config: error: %s\n", e.what());
    }
    try {
        const auto ctx = gl::HeadlessContext::create();
        const gl::ContextInfo& g = ctx->info();
        std::printf("EGL: %s (%s, EGL %s)\n", g.platform.c_str(), g.eglVendor.c_str(),
                    g.eglVersion.c_str());
        if (!g.deviceChoice.empty()) std::printf("EGL device: %s\n", g.deviceChoice.c_str());
        std::printf("GL vendor: %s\nGL renderer: %s%s\nGL version: %s\nGLSL version: %s\n",
                    g.vendor.c_str(), g.renderer.c_str(), g.software ? " (software)" : "",
                    g.version.c_str(), g.glslVersion.c_str());
    } catch (const Error& e) {
        std::printf("GL: unavailable: %s\n", e.what());
    }
}
}  // namespace

void addInfoCommands(CLI::App& app, CLI::App&, CommandContext&) {
    auto* cmd = app.add_subcommand(
        "info", "Print versions, the OCIO config and the GL context: paste this into bug reports");
    cmd->callback(printInfo);
}

}  // namespace dustdome::tools
