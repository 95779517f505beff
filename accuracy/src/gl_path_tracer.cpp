#include "dustdome/accuracy/gl_path_tracer.h"

#include "dustdome/base/error.h"
#include "dustdome/gl/buffer.h"
#include "dustdome/gl/embedded_shader.h"
#include "dustdome/gl/shader.h"
#include "dustdome/gl/error.h"
#include "medium_scales.h"

#include <glm/gtc/type_ptr.hpp>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <string>
#include <vector>

namespace dustdome::accuracy_shaders {
std::span<const EmbeddedFile> embeddedFiles();  // accuracy/shaders, embedded by CMake
}

namespace dustdome::accuracy {

namespace {

constexpr int k_maxStars = 8;  // path_trace.comp MAX_STARS
// Paths per invocation and dispatch: short dispatches (a GPU driver's watchdog), and a progress
// point between them.
constexpr int k_samplesPerDispatch = 16;
}  // namespace

ReferenceImage renderReferenceGl(const render::RenderScene& scene, const optics::HenyeyGreenstein& phase,
                                 const render::View& view, const ReferenceSettings& settings) {
    settings.validate();
    scene.validate();
    if (scene.emission || scene.background)
        throw Error("reference on the GL: emission and backgrounds are not ported (dust and stars only)");
    if (scene.stars.size() > std::size_t(k_maxStars))
        throw Error("reference on the GL: " + std::to_string(scene.stars.size()) + " stars; at most " +
                    std::to_string(k_maxStars) + " are ported");
    const volumes::DustGrid& dust = scene.dust->level(0);
    const volumes::GridDims& n = dust.dims();
    const volumes::Box box = dust.box();
    // The CPU reference's medium (path_tracer.cpp prepare()): no emission here, so its bounds are
    // the dust's box.
    const detail::MediumScales m = detail::mediumScales(scene, box);
    const double extent = m.extent;
    const glm::vec3 scale(float(m.scale[0]), float(m.scale[1]), float(m.scale[2]));
    const glm::vec3 majorant(float(m.majorant[0]), float(m.majorant[1]), float(m.majorant[2]));
    const std::array<double, 3>& interstellar = m.interstellar;

    gl::ShaderLibrary library({gl_shaders::embeddedFiles(), accuracy_shaders::embeddedFiles()});
    const gl::ComputeProgram program(library, "accuracy/path_trace.comp",
                                     {{"MAX_STARS", std::to_string(k_maxStars)}});
    GLuint texId = 0;
    glCreateTextures(GL_TEXTURE_3D, 1, &texId);
    const gl::Texture tex(texId);
    glTextureStorage3D(texId, 1, GL_R32F, n.nx, n.ny, n.nz);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
    glTextureSubImage3D(texId, 0, 0, 0, 0, n.nx, n.ny, n.nz, GL_RED, GL_FLOAT, dust.values().data());
    glTextureParameteri(texId, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    glTextureParameteri(texId, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    for (GLenum w : {GL_TEXTURE_WRAP_S, GL_TEXTURE_WRAP_T, GL_TEXTURE_WRAP_R})
        glTextureParameteri(texId, w, GL_CLAMP_TO_EDGE);

    // The region's pixels' directions, at their centres as renderReference takes them.
    const image::PixelRect r = view.region;
    const int w = std::max(0, r.x1 - r.x0), h = std::max(0, r.y1 - r.y0);
    std::vector<glm::vec4> directions(std::size_t(w) * std::size_t(h));
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const double u = 2.0 * (r.x0 + x + 0.5) / view.width - 1.0;
            const double v = 2.0 * (r.y0 + y + 0.5) / view.height - 1.0;
            directions[std::size_t(y) * std::size_t(w) + std::size_t(x)] = glm::vec4(glm::vec3(view.direction(u, v)), 0.0f);
        }
    ReferenceImage out;
    out.radiance = image::Image(view.width, view.height, {"R", "G", "B"});
    out.standardError = image::Image(view.width, view.height, {"R", "G", "B"});
    const int count = w * h * 3;
    if (count == 0) return out;
    const gl::Buffer dirs = gl::Buffer::withData(std::span<const glm::vec4>(directions));
    const std::vector<glm::vec2> zero(std::size_t(count), glm::vec2(0.0f));
    const gl::Buffer sums = gl::Buffer::withData(std::span<const glm::vec2>(zero), GL_DYNAMIC_COPY);

    // Positions relative to the camera (single precision where it matters, as march.comp).
    const glm::dvec3 cam = view.camera.position;
    program.use();
    auto loc = [&](const char* name) { return program.uniform(name); };
    glUniform1i(loc("u_count"), count);
    glUniform3f(loc("u_camera"), 0.0f, 0.0f, 0.0f);
    glUniform3fv(loc("u_boxOrigin"), 1, glm::value_ptr(glm::vec3(box.origin - cam)));
    glUniform3fv(loc("u_boxSize"), 1, glm::value_ptr(glm::vec3(box.size)));
    glUniform3fv(loc("u_scale"), 1, glm::value_ptr(scale));
    glUniform3fv(loc("u_majorant"), 1, glm::value_ptr(majorant));
    glUniform1f(loc("u_albedo"), float(m.albedo));
    glUniform1f(loc("u_extent"), float(extent));
    glUniform1f(loc("u_g"), float(phase.g()));
    glUniform1i(loc("u_maxScatterings"), settings.maxScatterings);
    glUniform1i(loc("u_stars"), int(scene.stars.size()));
    for (std::size_t s = 0; s < scene.stars.size(); ++s) {
        const render::RenderStar& star = scene.stars[s];
        const std::string i = "[" + std::to_string(s) + "]";
        glUniform3fv(loc(("u_starPos" + i).c_str()), 1, glm::value_ptr(glm::vec3(star.position - cam)));
        const glm::vec3 lum(float(star.luminosity.r), float(star.luminosity.g), float(star.luminosity.b));
        glUniform3fv(loc(("u_starLum" + i).c_str()), 1, glm::value_ptr(lum));
    }
    glBindTextureUnit(0, texId);
    dirs.bindStorage(0);
    sums.bindStorage(1);
    glFinish();
    const auto start = std::chrono::steady_clock::now();
    for (int done = 0, pass = 0; done < settings.samplesPerPixel; ++pass) {
        const int samples = std::min(k_samplesPerDispatch, settings.samplesPerPixel - done);
        glUniform1ui(loc("u_seed"), GLuint(settings.seed * 7919u + std::uint64_t(pass)));
        glUniform1i(loc("u_samples"), samples);
        glDispatchCompute(GLuint((count + 63) / 64), 1, 1);
        glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT);
        done += samples;
    }
    glFinish();
    out.stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const std::vector<glm::vec2> acc = sums.read<glm::vec2>(std::size_t(count));
    if (const GLenum e = glGetError(); e != GL_NO_ERROR)
        throw Error("reference on the GL: " + gl::errorMessage(e));
    const double ns = settings.samplesPerPixel;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            for (int c = 0; c < 3; ++c) {
                const glm::vec2 v = acc[(std::size_t(y) * std::size_t(w) + std::size_t(x)) * 3 + std::size_t(c)];
                const double mean = double(v.x) / ns;
                const double var = ns > 1 ? std::max(0.0, (double(v.y) - ns * mean * mean) / (ns - 1.0)) : 0.0;
                out.radiance.at(r.x0 + x, r.y0 + y, std::size_t(c)) = float(interstellar[std::size_t(c)] * mean);
                out.standardError.at(r.x0 + x, r.y0 + y, std::size_t(c)) = float(interstellar[std::size_t(c)] * std::sqrt(var / ns));
            }
    out.stats.paths = std::uint64_t(count) * std::uint64_t(settings.samplesPerPixel);
    return out;
}

}  // namespace dustdome::accuracy
