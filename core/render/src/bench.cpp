#include "dustdome/render/bench.h"

#include "dustdome/render/auto_quality.h"

#include "dustdome/base/check.h"
#include "dustdome/gl/buffer.h"
#include "dustdome/gl/shader.h"
#include "dustdome/optics/extinction.h"
#include "dustdome/optics/phase_function.h"
#include "dustdome/optics/table_cache.h"
#include "dustdome/render/channel_table.h"
#include "dustdome/render/cpu_renderer.h"
#include "dustdome/render/gpu_renderer.h"
#include "dustdome/render/multiple_scattering.h"
#include "dustdome/render/scene_preparer.h"
#include "dustdome/volumes/generator.h"
#include "lit_volume.h"
#include "march_shared.h"

#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/type_ptr.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <optional>

namespace dustdome::render_shaders {
std::span<const EmbeddedFile> embeddedFiles();
}
namespace dustdome::optics_shaders {
std::span<const EmbeddedFile> embeddedFiles();  // the table's μ grid (optics/table_mu.glsl)
}

namespace dustdome::render {

namespace {
using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }
double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v.empty() ? 0.0 : v[v.size() / 2];
}

// The benchmark nebula: the paper's generator (section 4.3) in a 2 pc box, a 4-level pyramid and
// the depths of up to five stars.
struct BenchScene {
    static constexpr glm::dvec3 k_stars[5] = {{0, 0, 0}, {0.3, 0.1, 0.1}, {-0.25, -0.1, 0.2},
                                              {0.1, -0.3, -0.15}, {-0.1, 0.25, -0.2}};
    volumes::Box box{{-1, -1, -1}, {2, 2, 2}};
    volumes::DustGrid dust;
    std::unique_ptr<volumes::DustPyramid> pyramid;
    std::vector<std::unique_ptr<volumes::StarIllumination>> illumination;

    BenchScene(int resolution, int stars) {
        const volumes::MemoryBudget budget = volumes::MemoryBudget::system();
        scene::DustGeneratorRecipe recipe;
        recipe.resolution = resolution;
        dust = volumes::generateNebula(recipe, box, 10.0, budget);
        pyramid = std::make_unique<volumes::DustPyramid>(dust, 4, budget);
        for (int s = 0; s < stars; ++s)
            illumination.push_back(std::make_unique<volumes::StarIllumination>(*pyramid, k_stars[s], budget));
    }
    RenderScene scene(int stars, const optics::ScatteringTable& table) const {
        RenderScene s;
        s.dust = pyramid.get();
        s.optics.albedo = 0.6;
        s.optics.extinctionRatio = optics::channelExtinctionRatios(3.1);
        s.optics.table = &table;
        for (int i = 0; i < stars; ++i) s.stars.push_back({k_stars[i], {1, 1, 1}, illumination[std::size_t(i)].get()});
        return s;
    }
};

gl::ShaderLibrary libraryAt(const std::filesystem::path& root) {
    gl::ShaderLibrary library(
        {gl_shaders::embeddedFiles(), optics_shaders::embeddedFiles(), render_shaders::embeddedFiles()});
    if (!root.empty()) library.setSourceRoot(root);
    return library;
}

// The trivial one-fetch kernel (shaders/render/trivial_march.comp) over one view's rays, or with
// a table (TABLE_FETCH) the two-fetch floor of the paper's algorithm, reading the GPU's table.
class TrivialMarch {
public:
    TrivialMarch(const volumes::DustGrid& dust, const View& view, double step,
                 const std::filesystem::path& shaderRoot, const ChannelTable* table = nullptr)
        : m_library(libraryAt(shaderRoot)),
          m_program(m_library, "render/trivial_march.comp", {{"TABLE_FETCH", table ? "1" : "0"}}),
          m_width(view.width), m_height(view.height) {
        GLuint id = 0;
        glCreateTextures(GL_TEXTURE_3D, 1, &id);
        m_dust = gl::Texture(id);
        const auto n = dust.dims();
        if (table) {
            // RG32F, as march.comp's one-star pass: the dust twice (the fetch's cost, not its use).
            std::vector<float> rg;
            rg.reserve(dust.values().size() * 2);
            for (float v : dust.values()) rg.insert(rg.end(), {v, v});
            glTextureStorage3D(id, 1, GL_RG32F, n.nx, n.ny, n.nz);
            glTextureSubImage3D(id, 0, 0, 0, 0, n.nx, n.ny, n.nz, GL_RG, GL_FLOAT, rg.data());
        } else {
            glTextureStorage3D(id, 1, GL_R32F, n.nx, n.ny, n.nz);
            glTextureSubImage3D(id, 0, 0, 0, 0, n.nx, n.ny, n.nz, GL_RED, GL_FLOAT, dust.values().data());
        }
        glTextureParameteri(id, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
        glTextureParameteri(id, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
        if (table) {
            glCreateTextures(GL_TEXTURE_2D, 1, &id);
            m_table = gl::Texture(id);
            glTextureStorage2D(id, 1, GL_RGBA32F, table->muBins, table->rows);
            glTextureSubImage2D(id, 0, 0, 0, table->muBins, table->rows, GL_RGBA, GL_FLOAT, table->rgba.data());
            for (GLenum p : {GL_TEXTURE_MIN_FILTER, GL_TEXTURE_MAG_FILTER}) glTextureParameteri(id, p, GL_LINEAR);
            for (GLenum p : {GL_TEXTURE_WRAP_S, GL_TEXTURE_WRAP_T}) glTextureParameteri(id, p, GL_CLAMP_TO_EDGE);
        }
        glCreateTextures(GL_TEXTURE_2D, 1, &id);
        m_out = gl::Texture(id);
        glTextureStorage2D(id, 1, GL_RGBA32F, m_width, m_height);
        const std::uint32_t zero = 0;
        m_counter = gl::Buffer::withData<std::uint32_t>({&zero, 1}, GL_DYNAMIC_READ);
        m_program.use();
        glUniformMatrix3fv(m_program.uniform("u_rayBasis"), 1, GL_FALSE, glm::value_ptr(glm::mat3(view.rayBasis)));
        glUniform2i(m_program.uniform("u_size"), m_width, m_height);
        glUniform3fv(m_program.uniform("u_boxOrigin"), 1, glm::value_ptr(glm::vec3(dust.box().origin - view.camera.position)));
        glUniform3fv(m_program.uniform("u_boxSize"), 1, glm::value_ptr(glm::vec3(dust.box().size)));
        glUniform1f(m_program.uniform("u_step"), float(step * dust.voxelLength()));
        if (table) {
            glUniform1f(m_program.uniform("u_tableInvStep"), float(1.0 / table->step));
            glUniform1f(m_program.uniform("u_tableLastRow"), float(table->rows - 1));
            glUniform1f(m_program.uniform("u_tableInvRows"), 1.0f / float(table->rows));
            glUniform1f(m_program.uniform("u_voxelLength"), float(dust.voxelLength()));
        }
    }
    // One dispatch, waited for; returns seconds. samples: the steps marched.
    double run(std::uint32_t& samples) {
        const std::uint32_t zero = 0;
        m_program.use();
        glBindTextureUnit(0, m_dust.id());
        if (m_table.id()) glBindTextureUnit(1, m_table.id());
        glBindImageTexture(0, m_out.id(), 0, GL_FALSE, 0, GL_WRITE_ONLY, GL_RGBA32F);
        m_counter.bindStorage(0);
        glNamedBufferSubData(m_counter.id(), 0, sizeof zero, &zero);
        const auto t = Clock::now();
        glDispatchCompute(GLuint((m_width + 7) / 8), GLuint((m_height + 7) / 8), 1);
        glMemoryBarrier(GL_BUFFER_UPDATE_BARRIER_BIT);
        samples = m_counter.read<std::uint32_t>(1)[0];  // waits for the dispatch
        return since(t);
    }

private:
    gl::ShaderLibrary m_library;
    gl::ComputeProgram m_program;
    gl::Texture m_dust, m_table, m_out;
    gl::Buffer m_counter;
    int m_width, m_height;
};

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
    const MarchSettings draft = presetSettings(scene::QualityPreset::Draft);
    MarchSettings settings = draft;
    if (options.stepVoxels > 0) settings.stepVoxels = options.stepVoxels;
    if (options.minTransmittance > 0) settings.minTransmittance = options.minTransmittance;
    result.stepVoxels = settings.stepVoxels;
    result.minTransmittance = settings.minTransmittance;
    result.size = size;
    result.resolution = res;
    result.repetitions = reps;

    const auto setup = Clock::now();
    const BenchScene bench(res, 5);
    optics::ScatteringTableCache cache;
    const auto table = cache.get(optics::ScatteringTableParams{});  // a = g = 0.6, 1000 x 72
    result.setupSeconds = since(setup);

    const RenderCamera camera{{0, 0, 3.2}, glm::dmat3(1.0)};
    const View view = perspectiveView(camera, 40, size, size);
    GpuRenderer renderer;
    if (!options.shaderRoot.empty()) renderer.setShaderSourceRoot(options.shaderRoot);
    TrivialMarch trivial(bench.dust, view, settings.stepVoxels, options.shaderRoot);
    result.trivial.name = "trivial one-fetch march";
    std::uint32_t samples = 0;
    trivial.run(samples);  // warm-up
    result.samplesPerFrame = samples;

    struct Config {
        const char* name;
        int stars, multires;
        double paper;
        bool exact;
    };
    const Config configs[] = {{"1 star", 1, 0, 7.5, false},
                              {"1 star, 3 multires levels", 1, 3, 6.1, false},
                              {"2 stars", 2, 0, 4.7, false},
                              {"3 stars", 3, 0, 3.6, false},
                              {"4 stars", 4, 0, 2.5, false},
                              {"5 stars", 5, 0, 1.9, false},
                              {"1 star, exact source", 1, 0, 7.5, true},
                              {"5 stars, exact source", 5, 0, 1.9, true}};
    for (const Config& c : configs) {
        if (c.stars > options.maxStars) continue;
        RenderBenchRow row{c.name, c.stars, c.multires, c.exact, c.paper, {}, 0, 0, 0, 0, 0, {}};
        const RenderScene scene = bench.scene(c.stars, *table);
        settings.multiresLevels = c.multires;
        settings.exactSource = c.exact;
        renderer.render(scene, view, settings);  // warm-up: uploads, compilation
        if (!c.exact) {
            // Without the stars' point images, which are the same in both and would dominate
            // the relative RMS.
            MarchSettings lit = settings;
            lit.drawStars = false;
            MarchSettings exact = lit;
            exact.exactSource = true;
            row.errorVsExact = imageError(renderer.render(scene, view, lit), renderer.render(scene, view, exact));
        }
        // Every timed frame from a camera moved by a hair (1e-9 pc), as in a fly-through: the lit
        // volume is baked again each time (the bake is part of the frame).
        View moved = view;
        View bakeOnly = view;
        bakeOnly.region = {0, 0, 0, 0};  // nothing marched: the render is its bake (as bench bake)
        std::vector<double> ratios, shares, bakes;
        for (int r = 0; r < reps; ++r) {
            const double tt = trivial.run(samples);
            result.trivial.seconds.push_back(tt);
            moved.camera.position.x = view.camera.position.x + 1e-9 * (r + 1);
            auto t = Clock::now();
            renderer.render(scene, moved, settings);
            row.seconds.push_back(since(t));
            ratios.push_back(tt / row.seconds.back());
            if (!c.exact) {
                t = Clock::now();
                renderer.render(scene, moved, settings);  // the same camera: no bake
                shares.push_back(1.0 - since(t) / row.seconds.back());
                // The bake alone, from the next camera position, to glFinish.
                bakeOnly.camera.position.x = view.camera.position.x + 1e-9 * (r + 1) + 0.5e-9;
                glFinish();
                t = Clock::now();
                renderer.render(scene, bakeOnly, settings);
                glFinish();
                bakes.push_back(since(t));
            }
        }
        row.samplesPerSecond = samples / median(row.seconds);
        row.vsTrivial = median(ratios);
        if (!shares.empty()) row.bakeShare = median(shares);
        if (!bakes.empty()) {
            row.bakeSeconds = median(bakes);
            row.bakeTimedShare = row.bakeSeconds / median(row.seconds);
        }
        result.rows.push_back(row);
    }
    // The floor of the paper's algorithm: its two fetches per step (the dust and the GPU's own
    // table), no physics; paired with the trivial kernel as the rows are.
    if (const ChannelTable* ct = renderer.channelTable()) {
        TrivialMarch floor(bench.dust, view, settings.stepVoxels, options.shaderRoot, ct);
        result.floor.name = "two-fetch floor (no physics)";
        floor.run(samples);  // warm-up
        std::vector<double> ratios;
        for (int r = 0; r < reps; ++r) {
            const double tt = trivial.run(samples);
            result.trivial.seconds.push_back(tt);
            result.floor.seconds.push_back(floor.run(samples));
            ratios.push_back(tt / result.floor.seconds.back());
        }
        result.floor.samplesPerSecond = samples / median(result.floor.seconds);
        result.floor.vsTrivial = median(ratios);
    }
    if (const ChannelTable* ct = renderer.channelTable()) {
        result.tableError = ct->maxError;
        result.tableErrorInStandardErrors = ct->maxErrorInStandardErrors;
    }
    result.trivial.samplesPerSecond = samples / median(result.trivial.seconds);
    result.trivial.vsTrivial = 1.0;
    return result;
}

BakeBenchResult runBakeBench(const BakeBenchOptions& options) {
    BakeBenchResult result;
    result.renderer = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
    result.resolution = options.resolution;
    result.repetitions = options.repetitions;
    const BenchScene bench(options.resolution, 5);
    optics::ScatteringTableCache cache;
    const auto table = cache.get(optics::ScatteringTableParams{});  // a = g = 0.6, 1000 x 72
    {
        const volumes::DustGrid occ = occupancyGrid(bench.dust, GpuRenderer::k_occupancyBlock);
        std::size_t occupied = 0;
        for (float v : occ.values()) occupied += v > 0.0f ? 1 : 0;
        result.occupiedFraction = double(occupied) / double(occ.values().size());
    }
    const RenderCamera camera{{0, 0, 3.2}, glm::dmat3(1.0)};
    View view = perspectiveView(camera, 40, 64, 64);
    view.region = {0, 0, 0, 0};  // nothing marched: the render is its bake
    GpuRenderer renderer;
    if (!options.shaderRoot.empty()) renderer.setShaderSourceRoot(options.shaderRoot);
    MarchSettings settings = presetSettings(scene::QualityPreset::Draft);
    settings.drawStars = false;
    // The multiple scattering only for its moments' presence in the bake: its photons do not
    // change the bake's work, so a small solution does.
    MultipleScatteringParams mp;
    mp.photons = 20000;
    std::optional<MultipleScattering> ms;
    for (const bool multiple : {false, true}) {
        if (multiple && !options.multiple) continue;
        for (int stars = 1; stars <= 5; ++stars) {
            RenderScene scene = bench.scene(stars, *table);
            if (multiple) {
                if (!ms) ms = computeMultipleScattering(bench.scene(5, *table), optics::HenyeyGreenstein(0.6), mp);
                scene.multipleScattering = &*ms;
            }
            BakeBenchRow row{stars, multiple, {}};
            View moved = view;
            for (int r = -1; r < options.repetitions; ++r) {  // r = -1: uploads and compilation
                moved.camera.position.x = view.camera.position.x + 1e-9 * (r + 2);
                glFinish();
                const auto t = Clock::now();
                renderer.render(scene, moved, settings);
                glFinish();
                if (r >= 0) row.seconds.push_back(since(t));
            }
            result.rows.push_back(row);
        }
    }
    return result;
}

std::string formatBakeBench(const BakeBenchResult& r) {
    std::string s = "renderer: " + r.renderer + "\n";
    char line[256];
    std::snprintf(line, sizeof line,
                  "the lit volume's bake of a %d^3 nebula (%.1f%% of its voxels in occupied blocks), median "
                  "of %d bakes, each to glFinish\n",
                  r.resolution, 100.0 * r.occupiedFraction, r.repetitions);
    s += line;
    std::snprintf(line, sizeof line, "%-6s %-10s %10s %10s %10s\n", "stars", "multiple", "ms", "min ms", "max ms");
    s += line;
    for (const BakeBenchRow& w : r.rows) {
        const auto [lo, hi] = std::minmax_element(w.seconds.begin(), w.seconds.end());
        std::snprintf(line, sizeof line, "%-6d %-10s %10.1f %10.1f %10.1f\n", w.stars, w.multiple ? "object" : "-",
                      1e3 * median(w.seconds), 1e3 * *lo, 1e3 * *hi);
        s += line;
    }
    return s;
}

ImageError imageError(const image::Image& image, const image::Image& reference, int blockSize) {
    DD_CHECK(image.width == reference.width && image.height == reference.height);
    const std::size_t channels = std::min<std::size_t>(3, std::min(image.channelCount(), reference.channelCount()));
    double diff = 0.0, ref = 0.0;
    struct Block {
        double diff = 0.0, ref = 0.0;
    };
    const int bw = (image.width + blockSize - 1) / blockSize, bh = (image.height + blockSize - 1) / blockSize;
    std::vector<Block> blocks(std::size_t(bw) * std::size_t(bh));
    for (int y = 0; y < image.height; ++y)
        for (int x = 0; x < image.width; ++x)
            for (std::size_t c = 0; c < channels; ++c) {
                const double b = double(reference.at(x, y, c)), d = double(image.at(x, y, c)) - b;
                Block& k = blocks[std::size_t(y / blockSize) * std::size_t(bw) + std::size_t(x / blockSize)];
                k.diff += d * d;
                k.ref += b * b;
                diff += d * d;
                ref += b * b;
            }
    ImageError e;
    e.rms = ref > 0.0 ? std::sqrt(diff / ref) : (diff > 0.0 ? 1.0 : 0.0);
    double brightest = 0.0;
    for (const Block& k : blocks) brightest = std::max(brightest, k.ref);
    for (const Block& k : blocks)
        if (k.ref > 0.0 && k.ref >= k_errorBlockFloor * brightest)
            e.worstBlock = std::max(e.worstBlock, std::sqrt(k.diff / k.ref));
    return e;
}

std::string formatRenderBench(const RenderBenchResult& r) {
    std::string s = "renderer: " + r.renderer + "\n";
    char line[320];
    std::snprintf(line, sizeof line,
                  "%dx%d from a %d^3 nebula, step %.3g voxel, min transmittance %.3g (draft preset unless "
                  "set), %.4g M samples per frame, median of %d\n",
                  r.size, r.size, r.resolution, r.stepVoxels, r.minTransmittance, r.samplesPerFrame / 1e6,
                  r.repetitions);
    s += line;
    std::snprintf(line, sizeof line, "setup (generate, illuminate 5 stars x 4 levels, table): %.2f s\n",
                  r.setupSeconds);
    s += line;
    std::snprintf(line, sizeof line,
                  "the GPU's table: interpolation error at most %.1e of its largest value, %.2f Monte-Carlo "
                  "standard errors\n",
                  r.tableError, r.tableErrorInStandardErrors);
    s += line;
    std::snprintf(line, sizeof line, "%-28s %9s %9s %14s %10s %8s %8s %9s %10s %11s\n", "configuration", "fps",
                  "paper", "Msamples/s", "vs trivial", "bake", "bake ms", "bake/fr", "vs exact", "worst 8x8");
    s += line;
    auto row = [&](const RenderBenchRow& w, bool lit, bool paper, double vsTrivial) {
        char bake[16] = "-", bakeMs[16] = "-", bakeTimed[16] = "-", rms[16] = "-", block[16] = "-", fps[16] = "-";
        if (lit) {
            std::snprintf(bake, sizeof bake, "%.1f%%", 100.0 * w.bakeShare);
            std::snprintf(bakeMs, sizeof bakeMs, "%.1f", 1e3 * w.bakeSeconds);
            std::snprintf(bakeTimed, sizeof bakeTimed, "%.1f%%", 100.0 * w.bakeTimedShare);
            std::snprintf(rms, sizeof rms, "%.2f%%", 100.0 * w.errorVsExact.rms);
            std::snprintf(block, sizeof block, "%.2f%%", 100.0 * w.errorVsExact.worstBlock);
        }
        if (paper) std::snprintf(fps, sizeof fps, "%.1f", w.paperFps);
        std::snprintf(line, sizeof line, "%-28s %9.2f %9s %14.1f %9.1f%% %8s %8s %9s %10s %11s\n", w.name.c_str(),
                      w.medianFps(), fps, w.samplesPerSecond / 1e6, 100.0 * vsTrivial, bake, bakeMs, bakeTimed, rms,
                      block);
        s += line;
    };
    for (const RenderBenchRow& w : r.rows) row(w, !w.exactSource, true, w.vsTrivial);
    if (!r.floor.seconds.empty()) row(r.floor, false, false, r.floor.vsTrivial);
    row(r.trivial, false, false, 1.0);
    s += "(vs trivial: median over repetitions of the trivial kernel's time over the row's, each "
         "pair timed back to back; every frame from a moved camera, so the lit volume's bake is in "
         "it; bake: its share of the frame (1 - a frame without a bake over one with it); bake ms: the bake "
         "alone (an empty region's render, to glFinish), and bake/fr its median over the frame's median; vs exact, worst 8x8: the image's relative RMS error "
         "against the exact per-sample source (exact source rows, the paper's kernel), over the "
         "image and in its worst 8x8 block; Msamples/s counts the level-0 steps without skipping; "
         "the two-fetch floor is the paper's per-step texture fetches alone, dust and table, the "
         "most any kernel of its algorithm can reach)\n";
    return s;
}

namespace {

// sqrt(Σ (a − b)²) and sqrt(Σ b²) over every pixel and channel.
struct RmsSums {
    double diff2 = 0, ref2 = 0;
    void add(const image::Image& got, const image::Image& ref) {
        DD_CHECK(got.pixels.size() == ref.pixels.size());
        for (std::size_t i = 0; i < ref.pixels.size(); ++i) {
            const double d = double(got.pixels[i]) - double(ref.pixels[i]);
            diff2 += d * d;
            ref2 += double(ref.pixels[i]) * double(ref.pixels[i]);
        }
    }
    double relative() const { return ref2 > 0 ? std::sqrt(diff2 / ref2) : 0.0; }
};

// A box filter by an integer factor.
image::Image shrink(const image::Image& in, int f) {
    image::Image out(in.width / f, in.height / f, in.channels);
    for (int y = 0; y < out.height; ++y)
        for (int x = 0; x < out.width; ++x)
            for (std::size_t c = 0; c < in.channelCount(); ++c) {
                double s = 0;
                for (int dy = 0; dy < f; ++dy)
                    for (int dx = 0; dx < f; ++dx) s += double(in.at(x * f + dx, y * f + dy, c));
                out.at(x, y, c) = float(s / (f * f));
            }
    return out;
}

}  // namespace

PresetBenchResult runPresetBench(const PresetBenchOptions& options) {
    PresetBenchResult result;
    result.options = options;
    PresetBenchOptions& o = result.options;
    if (o.quick) {
        o.resolution = 32;
        o.errorSize = 32;
        o.timeSize = 64;
        o.repetitions = 1;
        o.referenceStep = 0.25;
    }
    result.renderer = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
    const BenchScene bench(o.resolution, 2);
    optics::ScatteringTableCache cache;
    const auto table = cache.get(optics::ScatteringTableParams{});
    const RenderScene scene = bench.scene(2, *table);
    // Outside the nebula (as `bench render`), and inside it looking past both stars.
    const RenderCamera outside{{0, 0, 3.2}, glm::dmat3(1.0)};
    const RenderCamera inside{{0.15, -0.1, 0.75}, glm::dmat3(glm::rotate(glm::dmat4(1.0), 0.3, glm::dvec3(0, 1, 0)))};
    const std::vector<View> views = {perspectiveView(outside, 40, o.errorSize, o.errorSize),
                                      perspectiveView(inside, 70, o.errorSize, o.errorSize)};
    const View timeView = perspectiveView(outside, 40, o.timeSize, o.timeSize);
    GpuRenderer gpu;
    if (!o.shaderRoot.empty()) gpu.setShaderSourceRoot(o.shaderRoot);

    // The reference: the CPU renderer in double precision, fine steps, no termination to speak
    // of, at the multires level count of the settings it is compared with.
    std::map<int, std::vector<image::Image>> references;
    auto reference = [&](int multires) -> const std::vector<image::Image>& {
        auto& r = references[multires];
        if (r.empty()) {
            MarchSettings s;
            s.stepVoxels = o.referenceStep;
            s.minTransmittance = 1e-7;
            s.multiresLevels = multires;
            s.drawStars = false;
            s.jitter = false;  // the fine steps' midpoints
            for (const View& v : views) r.push_back(renderCpu(scene, v, s));
        }
        return r;
    };
    auto error = [&](const RenderScene& sc, MarchSettings s, int referenceMultires) {
        s.drawStars = false;
        RmsSums sums;
        const auto& ref = reference(referenceMultires);
        for (std::size_t i = 0; i < views.size(); ++i) sums.add(gpu.render(sc, views[i], s), ref[i]);
        return sums.relative();
    };
    auto time = [&](const RenderScene& sc, MarchSettings s, const View& v) {
        s.drawStars = false;
        gpu.render(sc, v, s);  // warm-up
        std::vector<double> t;
        for (int r = 0; r < o.repetitions; ++r) {
            const auto start = Clock::now();
            gpu.render(sc, v, s);
            t.push_back(since(start));
        }
        return median(t);
    };
    auto add = [&](std::string group, std::string name, const MarchSettings& s, int referenceMultires,
                   const RenderScene& sc = RenderScene{}) {
        const RenderScene& use = sc.dust ? sc : scene;
        result.rows.push_back({std::move(name), std::move(group), error(use, s, referenceMultires), time(use, s, timeView)});
    };
    // The knob's own effect: against the GPU at the base settings with only the knob at its
    // finest (the threshold at 1e-7, the default 1000-row table).
    auto isolated = [&](std::string group, std::string name, const RenderScene& sc, MarchSettings s,
                        const RenderScene& refScene, MarchSettings refSettings) {
        s.drawStars = refSettings.drawStars = false;
        RmsSums sums;
        for (const View& v : views) sums.add(gpu.render(sc, v, s), gpu.render(refScene, v, refSettings));
        result.rows.push_back({std::move(name), std::move(group), sums.relative(), time(sc, s, timeView)});
    };

    const std::pair<const char*, scene::QualityPreset> presets[] = {
        {"draft", scene::QualityPreset::Draft}, {"preview", scene::QualityPreset::Preview},
        {"final", scene::QualityPreset::Final}};
    for (const auto& [name, preset] : presets) {
        // As a frame gets them (frameMarchSettings: the automatic multires rule per camera),
        // each view against the reference at its own level count.
        RmsSums sums;
        for (std::size_t i = 0; i < views.size(); ++i) {
            MarchSettings s = frameMarchSettings(preset, scene, views[i].camera.position);
            s.drawStars = false;
            sums.add(gpu.render(scene, views[i], s), reference(s.multiresLevels)[i]);
        }
        const MarchSettings timed = frameMarchSettings(preset, scene, timeView.camera.position);
        result.rows.push_back({name, "preset", sums.relative(), time(scene, timed, timeView)});
    }
    // The per-pixel jitter of the steps (issue 19 item 6; MarchSettings::jitter): each preset
    // again with its samples at the steps' midpoints, against the same reference. The jitter
    // must not add error (it applies only without multires levels: jittersLevel).
    for (const auto& [name, preset] : presets) {
        RmsSums sums;
        for (std::size_t i = 0; i < views.size(); ++i) {
            MarchSettings s = frameMarchSettings(preset, scene, views[i].camera.position);
            s.drawStars = false;
            s.jitter = false;
            sums.add(gpu.render(scene, views[i], s), reference(s.multiresLevels)[i]);
        }
        MarchSettings timed = frameMarchSettings(preset, scene, timeView.camera.position);
        timed.jitter = false;
        result.rows.push_back({std::string(name) + ", midpoint samples", "jitter", sums.relative(),
                               time(scene, timed, timeView)});
    }
    MarchSettings base;  // step 0.5, min transmittance 1e-4, multires 0
    for (double step : {2.0, 1.0, 0.5, 0.25}) {
        MarchSettings s = base;
        s.stepVoxels = step;
        char n[64];
        std::snprintf(n, sizeof n, "step %.3g voxel", step);
        add("step", n, s, 0);
    }
    for (double t : {1e-2, 1e-3, 1e-4, 1e-5}) {
        MarchSettings s = base;
        s.minTransmittance = t;
        char n[64];
        std::snprintf(n, sizeof n, "min transmittance %.0e", t);
        MarchSettings fine = base;
        fine.minTransmittance = 1e-7;
        isolated("termination", n, scene, s, scene, fine);
    }
    // Multires: the change it makes against no multires (wide-range multiple scattering is
    // part of the model, not an error), and what it costs.
    for (int levels = 1; levels <= 3; ++levels) {
        MarchSettings s = base;
        s.multiresLevels = levels;
        add("multires", std::to_string(levels) + " levels (change vs 0)", s, 0);
    }
    // Table resolution: fewer τ rows (same photons per row) against the reference with the
    // default 1000 rows.
    for (int rows : {26, 101, 251}) {
        optics::ScatteringTableParams p;
        p.grid.tauCount = rows;
        const auto t = cache.get(p);
        const RenderScene sc = bench.scene(2, *t);
        isolated("table", std::to_string(rows) + " tau rows", sc, base, scene, base);
    }
    // Face resolution: one cube face from inside the nebula at 1/4 and 1/2 of a reference face,
    // compared after box-filtering the reference down; the time is that face's.
    {
        const int full = 4 * std::max(8, o.errorSize / 2);
        MarchSettings s = base;
        s.drawStars = false;
        const image::Image ref = gpu.render(scene, cubeFaceView(inside, glm::dmat3(1.0), image::CubeFace::NegZ, full), s);
        for (int f : {4, 2}) {
            const View v = cubeFaceView(inside, glm::dmat3(1.0), image::CubeFace::NegZ, full / f);
            RmsSums sums;
            sums.add(gpu.render(scene, v, s), shrink(ref, f));
            result.rows.push_back({"face " + std::to_string(full / f) + " (vs " + std::to_string(full) + ")",
                                   "face", sums.relative(), time(scene, s, v)});
        }
    }
    return result;
}

std::string formatPresetBench(const PresetBenchResult& r) {
    const PresetBenchOptions& o = r.options;
    std::string s = "renderer: " + r.renderer + "\n";
    char line[320];
    std::snprintf(line, sizeof line,
                  "%d^3 generated nebula, 2 stars; error: relative RMS against the CPU reference (step %.3g "
                  "voxel, double precision) over %dx%d images from outside and inside; time: median of %d "
                  "GPU frames of %dx%d from outside\n",
                  o.resolution, o.referenceStep, o.errorSize, o.errorSize, o.repetitions, o.timeSize, o.timeSize);
    s += line;
    std::snprintf(line, sizeof line, "%-12s %-34s %12s %10s\n", "group", "setting", "rms error", "time (s)");
    s += line;
    for (const PresetBenchRow& row : r.rows) {
        std::snprintf(line, sizeof line, "%-12s %-34s %12.2e %10.3f\n", row.group.c_str(), row.name.c_str(),
                      row.rmsError, row.seconds);
        s += line;
    }
    s += "(presets and steps: against the CPU reference; the other knobs at the base (step 0.5 voxel, min "
         "transmittance 1e-4, no multires, the 1000-row table), each against the GPU with only that knob at "
         "its finest: termination vs 1e-7, table vs 1000 rows, multires vs none (the change it makes), face vs "
         "a 4x finer face box-filtered down (time: that face alone))\n";
    return s;
}

}  // namespace dustdome::render

namespace dustdome::render {

// ---- dustdome bench lit-zones ----------------------------------------------------------

LitZoneBenchResult runLitZoneBench(const LitZoneBenchOptions& options) {
    LitZoneBenchResult result;
    result.options = options;
    result.renderer = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
    const BenchScene bench(options.resolution, 5);
    optics::ScatteringTableCache cache;
    const auto table = cache.get(optics::ScatteringTableParams{});  // a = g = 0.6, 1000 x 72
    MarchSettings settings = presetSettings(scene::QualityPreset::Draft);
    settings.multiresLevels = 0;
    settings.drawStars = false;
    // The camera outside (the paper's), inside the dust, and inside it a few voxels from the
    // first star: where 1/r² and μ change fastest.
    const double l = bench.dust.voxelLength();
    const RenderCamera cameras[] = {
        {{0, 0, 3.2}, glm::dmat3(1.0)},
        {{0.15, -0.1, 0.75}, glm::dmat3(glm::rotate(glm::dmat4(1.0), 0.3, glm::dvec3(0, 1, 0)))},
        {{0.0, 0.0, 6.0 * l}, glm::dmat3(glm::rotate(glm::dmat4(1.0), 0.5, glm::dvec3(1, 0, 0)))}};
    GpuRenderer renderer;
    for (const int stars : {1, 5}) {
        const RenderScene scene = bench.scene(stars, *table);
        for (const RenderCamera& camera : cameras) {
            const View view = perspectiveView(camera, 60, options.size, options.size);
            MarchSettings exact = settings;
            exact.exactSource = true;
            const image::Image reference = renderer.render(scene, view, exact);
            // A hair's move per frame, as in bench render, so that every lit frame bakes.
            auto timed = [&](const MarchSettings& s) {
                std::vector<double> t;
                View moved = view;
                for (int r = 0; r < options.repetitions; ++r) {
                    moved.camera.position.x = view.camera.position.x + 1e-9 * (r + 1);
                    const auto start = Clock::now();
                    renderer.render(scene, moved, s);
                    t.push_back(since(start));
                }
                return median(t);
            };
            const double exactSeconds = timed(exact);
            auto measure = [&](double starZone, double cameraZone) {
                MarchSettings s = settings;
                s.litStarZoneVoxels = starZone;
                s.litCameraZoneVoxels = cameraZone;
                LitZoneBenchRow row{stars, camera.position, starZone, cameraZone,
                                    imageError(renderer.render(scene, view, s), reference), 0.0};
                row.timeVsExact = timed(s) / exactSeconds;
                result.rows.push_back(row);
            };
            for (const double z : options.zones) measure(z, march::k_litCameraZoneVoxels);
            for (const double z : options.zones)
                if (z != march::k_litCameraZoneVoxels) measure(march::k_litStarZoneVoxels, z);
        }
    }
    return result;
}

std::string formatLitZoneBench(const LitZoneBenchResult& r) {
    std::string s = "renderer: " + r.renderer + "\n";
    char line[256];
    std::snprintf(line, sizeof line,
                  "%dx%d, 60 deg, from the %d^3 bench nebula, draft step, no multires; the lit volume "
                  "against the exact per-sample source, median of %d frames each\n",
                  r.options.size, r.options.size, r.options.resolution, r.options.repetitions);
    s += line;
    std::snprintf(line, sizeof line, "%-6s %-22s %10s %12s %9s %11s %13s\n", "stars", "camera (pc)",
                  "star zone", "camera zone", "rms", "worst 8x8", "time vs exact");
    s += line;
    for (const LitZoneBenchRow& w : r.rows) {
        char cam[64];
        std::snprintf(cam, sizeof cam, "%.3g, %.3g, %.3g", w.camera.x, w.camera.y, w.camera.z);
        std::snprintf(line, sizeof line, "%-6d %-22s %10.3g %12.3g %8.3f%% %10.3f%% %12.2f\n", w.stars,
                      cam, w.starZoneVoxels, w.cameraZoneVoxels, 100.0 * w.error.rms,
                      100.0 * w.error.worstBlock, w.timeVsExact);
        s += line;
    }
    s += "zones in level-0 voxel edges (the defaults: star " + std::to_string(int(march::k_litStarZoneVoxels)) +
         ", camera " + std::to_string(int(march::k_litCameraZoneVoxels)) +
         "); rms, worst 8x8: relative RMS over the image and in its worst 8x8 block (imageError); "
         "time vs exact: the lit frame's time (bake included) over the exact source's\n";
    return s;
}

}  // namespace dustdome::render
