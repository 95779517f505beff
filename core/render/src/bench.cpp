#include "dustdome/render/bench.h"

#include "dustdome/gl/buffer.h"
#include "dustdome/gl/shader.h"
#include "dustdome/optics/extinction.h"
#include "dustdome/optics/table_cache.h"
#include "dustdome/render/gpu_renderer.h"
#include "dustdome/volumes/generator.h"

#include <glm/gtc/type_ptr.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <memory>

namespace dustdome::render_shaders {
std::span<const EmbeddedFile> embeddedFiles();
}

namespace dustdome::render {

namespace {
using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }
double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v.empty() ? 0.0 : v[v.size() / 2];
}
}  // namespace

double RenderBenchRow::medianFps() const {
    const double s = median(seconds);
    return s > 0 ? 1.0 / s : 0.0;
}

RenderBenchResult runRenderBench(const RenderBenchOptions& options) {
    RenderBenchResult result;
    result.renderer = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
    const int size = options.quick ? 128 : options.size;
    const int res = options.quick ? 48 : options.resolution;
    const int reps = options.quick ? 2 : options.repetitions;

    // The scene: the paper's generator (section 4.3) in a 2 pc box, one to five stars.
    const auto setup = Clock::now();
    const volumes::MemoryBudget budget = volumes::MemoryBudget::system();
    const volumes::Box box{{-1, -1, -1}, {2, 2, 2}};
    scene::DustGeneratorRecipe recipe;
    recipe.resolution = res;
    const volumes::DustGrid dust = volumes::generateNebula(recipe, box, 10.0, budget);
    const volumes::DustPyramid pyramid(dust, 4, budget);
    const glm::dvec3 starPositions[5] = {{0, 0, 0}, {0.3, 0.1, 0.1}, {-0.25, -0.1, 0.2},
                                         {0.1, -0.3, -0.15}, {-0.1, 0.25, -0.2}};
    std::vector<std::unique_ptr<volumes::StarIllumination>> illumination;
    for (const glm::dvec3& p : starPositions)
        illumination.push_back(std::make_unique<volumes::StarIllumination>(pyramid, p, budget));
    optics::ScatteringTableCache cache;
    const auto table = cache.get(optics::ScatteringTableParams{});  // a = g = 0.6, 1000 x 72
    result.setupSeconds = since(setup);

    RenderScene scene;
    scene.dust = &pyramid;
    scene.optics.albedo = 0.6;
    scene.optics.extinctionRatio = optics::channelExtinctionRatios(3.1);
    scene.optics.table = table.get();
    const RenderCamera camera{{0, 0, 3.2}, glm::dmat3(1.0)};
    const View view = perspectiveView(camera, 40, size, size);

    GpuRenderer renderer;
    MarchSettings settings;

    // The trivial kernel over the same rays and steps (level 0, no skipping).
    const gl::ShaderLibrary library({gl_shaders::embeddedFiles(), render_shaders::embeddedFiles()});
    gl::ComputeProgram trivial(library, "render/trivial_march.comp");
    gl::Texture tex;
    {
        GLuint id = 0;
        glCreateTextures(GL_TEXTURE_3D, 1, &id);
        tex = gl::Texture(id);
        glTextureStorage3D(id, 1, GL_R32F, dust.dims().nx, dust.dims().ny, dust.dims().nz);
        glTextureSubImage3D(id, 0, 0, 0, 0, dust.dims().nx, dust.dims().ny, dust.dims().nz, GL_RED,
                            GL_FLOAT, dust.values().data());
        glTextureParameteri(id, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
        glTextureParameteri(id, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    }
    gl::Texture out;
    {
        GLuint id = 0;
        glCreateTextures(GL_TEXTURE_2D, 1, &id);
        out = gl::Texture(id);
        glTextureStorage2D(id, 1, GL_RGBA32F, size, size);
    }
    const std::uint32_t zero = 0;
    const gl::Buffer counter = gl::Buffer::withData<std::uint32_t>({&zero, 1}, GL_DYNAMIC_READ);
    trivial.use();
    glUniformMatrix3fv(trivial.uniform("u_rayBasis"), 1, GL_FALSE, glm::value_ptr(glm::mat3(view.rayBasis)));
    glUniform2i(trivial.uniform("u_size"), size, size);
    glUniform3fv(trivial.uniform("u_boxOrigin"), 1, glm::value_ptr(glm::vec3(box.origin - camera.position)));
    glUniform3fv(trivial.uniform("u_boxSize"), 1, glm::value_ptr(glm::vec3(box.size)));
    glUniform1f(trivial.uniform("u_step"), float(settings.stepVoxels * dust.voxelLength()));
    glBindTextureUnit(0, tex.id());
    glBindImageTexture(0, out.id(), 0, GL_FALSE, 0, GL_WRITE_ONLY, GL_RGBA32F);
    counter.bindStorage(0);
    result.trivial.name = "trivial one-fetch march";
    std::uint32_t samples = 0;
    for (int r = 0; r <= reps; ++r) {
        glNamedBufferSubData(counter.id(), 0, sizeof zero, &zero);
        const auto t = Clock::now();
        glDispatchCompute(GLuint((size + 7) / 8), GLuint((size + 7) / 8), 1);
        glMemoryBarrier(GL_BUFFER_UPDATE_BARRIER_BIT);
        samples = counter.read<std::uint32_t>(1)[0];  // waits for the dispatch
        if (r > 0) result.trivial.seconds.push_back(since(t));  // the first run warms up
    }
    result.trivial.samplesPerSecond = samples / median(result.trivial.seconds);

    struct Config {
        const char* name;
        int stars, multires;
        double paper;
    };
    const Config configs[] = {{"1 star", 1, 0, 7.5},  {"1 star, 3 multires levels", 1, 3, 6.1},
                              {"2 stars", 2, 0, 4.7}, {"3 stars", 3, 0, 3.6},
                              {"4 stars", 4, 0, 2.5}, {"5 stars", 5, 0, 1.9}};
    for (const Config& c : configs) {
        RenderBenchRow row{c.name, c.stars, c.multires, c.paper, {}, 0};
        scene.stars.clear();
        for (int s = 0; s < c.stars; ++s)
            scene.stars.push_back({starPositions[s], {1, 1, 1}, illumination[std::size_t(s)].get()});
        settings.multiresLevels = c.multires;
        for (int r = 0; r <= reps; ++r) {
            const auto t = Clock::now();
            renderer.render(scene, view, settings);
            if (r > 0) row.seconds.push_back(since(t));
        }
        row.samplesPerSecond = samples / median(row.seconds);
        result.rows.push_back(row);
    }
    return result;
}

std::string formatRenderBench(const RenderBenchResult& r) {
    std::string s = "renderer: " + r.renderer + "\n";
    char line[256];
    std::snprintf(line, sizeof line, "setup (generate, illuminate 5 stars x 4 levels, table): %.2f s\n",
                  r.setupSeconds);
    s += line;
    std::snprintf(line, sizeof line, "%-28s %9s %9s %14s %9s\n", "configuration", "fps", "paper",
                  "Msamples/s", "vs limit");
    s += line;
    for (const RenderBenchRow& row : r.rows) {
        std::snprintf(line, sizeof line, "%-28s %9.2f %9.1f %14.1f %8.1f%%\n", row.name.c_str(),
                      row.medianFps(), row.paperFps, row.samplesPerSecond / 1e6,
                      100.0 * row.samplesPerSecond / r.trivial.samplesPerSecond);
        s += line;
    }
    std::snprintf(line, sizeof line, "%-28s %9.2f %9s %14.1f %8.1f%%\n", r.trivial.name.c_str(),
                  r.trivial.medianFps(), "-", r.trivial.samplesPerSecond / 1e6, 100.0);
    s += line;
    return s;
}

}  // namespace dustdome::render
