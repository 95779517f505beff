#include "dustdome/render/gpu_point_images.h"

#include "dustdome/base/check.h"
#include "dustdome/base/error.h"
#include "dustdome/gl/embedded_shader.h"
#include "dustdome/gl/error.h"

#include <glm/matrix.hpp>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <vector>

namespace dustdome::render_shaders {
std::span<const EmbeddedFile> embeddedFiles();  // core/render/shaders, embedded by CMake
}

namespace dustdome::render {

namespace {

// point_images.comp's Star (std430: seven vec4-sized members).
struct GpuStar {
    float target[4];
    float flux[4];
    float radii[4];
    float glare[4];
    std::int32_t box[4];
    std::int32_t written[4];
    std::uint32_t rows[4];
};
static_assert(sizeof(GpuStar) == 112);

constexpr int k_layerTile = 8;      // the drawing's layers meet on tiles of 8 x 8 pixels
constexpr GLuint k_localSize = 64;  // its other passes' work group
constexpr GLuint k_maxGroups = 65535;  // GL 4.5's least GL_MAX_COMPUTE_WORK_GROUP_COUNT

// A buffer kept from one add() to the next, reallocated only to grow (llvmpipe's allocation of
// the footprints' shapes, tens of MB at 4K, took as long as a pass).
void reserve(gl::Buffer& buffer, std::size_t& capacity, std::size_t bytes) {
    bytes = std::max<std::size_t>(16, bytes);
    if (buffer.id() && capacity >= bytes) return;
    capacity = std::max(bytes, capacity + capacity / 2);
    buffer = gl::Buffer::ofSize(capacity, GL_DYNAMIC_COPY);
}
template <class T>
void upload(gl::Buffer& buffer, std::size_t& capacity, const std::vector<T>& data) {
    reserve(buffer, capacity, data.size() * sizeof(T));
    if (!data.empty()) glNamedBufferSubData(buffer.id(), 0, GLsizeiptr(data.size() * sizeof(T)), data.data());
}

double seconds(std::chrono::steady_clock::time_point since) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

// Work groups for `groups` groups: two-dimensional past 65535 (point_images.comp's taskIndex).
void dispatchGroups(std::size_t groups) {
    if (groups == 0) return;
    const GLuint x = GLuint(std::min<std::size_t>(groups, k_maxGroups));
    const GLuint y = GLuint((groups + x - 1) / x);
    glDispatchCompute(x, y, 1);
}

}  // namespace

struct GpuPointImages::Programs {
    gl::ComputeProgram pass[5];
};

// point_images.comp's buffers, kept between frames.
struct GpuPointImages::Buffers {
    gl::Buffer stars, weights, rowTasks, rowSums, ceilingTasks, rowLost, drawTasks, shapes, rowExtents;
    std::size_t capacity[9] = {};
};

GpuPointImages::GpuPointImages()
    : m_library({gl_shaders::embeddedFiles(), render_shaders::embeddedFiles()}),
      m_buffers(std::make_unique<Buffers>()) {}
GpuPointImages::~GpuPointImages() = default;

const GpuPointImages::Programs& GpuPointImages::programs(const RayGenerator* rays) {
    // A linear view's programs under render/rays.glsl's own name (no generator has it).
    const std::string name(rays ? rays->shaderName() : "render/rays.glsl");
    auto it = m_programs.find(name);
    if (it == m_programs.end()) {
        gl::ShaderAliases aliases;
        if (rays) {
            m_library.addSet(rays->shaderFiles());
            aliases = {{"render/rays.glsl", name}};
        }
        auto make = [&](int pass) {
            gl::ShaderDefines defines{{"STAR_PASS", std::to_string(pass)}};
            if (!rays) defines.emplace_back("LINEAR_VIEW", "1");
            return gl::ComputeProgram(m_library, "render/point_images.comp", defines, aliases);
        };
        it = m_programs
                 .emplace(name, std::make_unique<Programs>(
                                    Programs{{make(1), make(2), make(3), make(4), make(5)}}))
                 .first;
    }
    return *it->second;
}

void GpuPointImages::add(const View& view, std::span<const PointSource> points,
                         const gl::Buffer& frame, bool premultiplyCoverage, PointFrame layout) {
    const auto start = std::chrono::steady_clock::now();
    if (view.width > 32768 || view.height > 32768)
        throw Error("the stars' GPU drawing takes images up to 32768 pixels wide (got " +
                    std::to_string(view.width) + " x " + std::to_string(view.height) + ")");
    if (layout.channels != 3 && layout.channels != 4)
        throw Error("the stars' GPU drawing adds to frames of 3 or 4 channels (got " +
                    std::to_string(layout.channels) + ")");
    m_stats = {};

    // Each point's setup, on the CPU (the one pointSetup the CPU drawing uses).
    std::vector<GpuStar> all(points.size());
    std::vector<char> shown(points.size(), 0);
    tbb::parallel_for(std::size_t(0), points.size(), [&](std::size_t i) {
        const PointSource& p = points[i];
        PointSetup s;
        if (!pointSetup(view, p.direction, p.flux, p.footprint, s)) return;
        GpuStar& g = all[i];
        const glm::dvec3 t = glm::normalize(s.target);
        g = {{float(t.x), float(t.y), float(t.z), float(s.sigma)},
             {float(p.flux.r), float(p.flux.g), float(p.flux.b), float(s.brightest)},
             // The float dot product of two unit vectors is within a few 1e-7 of the double
             // one: the rejection's cosine is lowered by 1e-6 so that it never drops a pixel
             // the angle keeps (the angle decides, as on the CPU).
             {float(s.coreRadius), float(s.haloRadius), float(s.radius), float(std::cos(s.radius) - 1e-6)},
             {float(s.tail), float(s.glareCeiling), float(s.glareCap), 0.0f},
             {s.box.x0, s.box.y0, s.box.x1, s.box.y1},
             {s.out.x0, s.out.y0, s.out.x1, s.out.y1},
             {0, std::uint32_t(s.box.y1 - s.box.y0), 0, 0}};
        shown[i] = 1;
    });
    std::vector<GpuStar> stars;
    stars.reserve(points.size());
    for (std::size_t i = 0; i < all.size(); ++i)
        if (shown[i]) stars.push_back(all[i]);
    all = {};
    if (m_profiling) m_stats.pointSetupSeconds = seconds(start);
    if (stars.empty()) return;

    // Row tasks: every footprint row for the sums, the written rows of the points under a
    // glare ceiling for its lost flux.
    std::vector<std::uint32_t> rowTasks, ceilingTasks;  // (point, y) pairs
    std::size_t rowCount = 0;
    for (const GpuStar& g : stars) rowCount += std::size_t(g.box[3] - g.box[1]);
    rowTasks.reserve(2 * rowCount);
    std::size_t shapeCount = 0;  // the boxes' pixels
    for (std::size_t i = 0; i < stars.size(); ++i) {
        GpuStar& g = stars[i];
        g.rows[0] = std::uint32_t(rowTasks.size() / 2);
        g.rows[3] = std::uint32_t(shapeCount);
        shapeCount += std::size_t(g.box[2] - g.box[0]) * std::size_t(g.box[3] - g.box[1]);
        DD_CHECK(shapeCount < (std::size_t(1) << 32));
        for (int y = g.box[1]; y < g.box[3]; ++y) rowTasks.insert(rowTasks.end(), {std::uint32_t(i), std::uint32_t(y)});
        g.rows[2] = std::uint32_t(ceilingTasks.size() / 2);
        if (g.glare[1] > 0.0f)
            for (int y = g.written[1]; y < g.written[3]; ++y)
                ceilingTasks.insert(ceilingTasks.end(), {std::uint32_t(i), std::uint32_t(y)});
    }
    const std::size_t rows = rowTasks.size() / 2, ceilingRows = ceilingTasks.size() / 2;

    // The drawing's layers: each point goes into the first layer after those of the earlier
    // points whose written rectangles meet its own (on tiles of k_layerTile² pixels: a shared
    // tile counts as meeting), so that within a layer no two points write one pixel and a pixel's
    // points are added in the points' order, layer after layer (deterministic, and the CPU's
    // order). Then DRAW takes one invocation per written row of a point, a layer per dispatch:
    // its lanes are rows of one point, alike in length (by row segments, one invocation per 32
    // pixels with every point that met them, the lanes diverged and each pixel was loaded and
    // stored once per point: the drawing took 0.36 s of the 0.64 s, measured at 4K with 40,000
    // stars at sky.exposure 6, docs/performance.md "The GPU drawing by layers").
    const int tilesX = (view.width + k_layerTile - 1) / k_layerTile;
    const int tilesY = (view.height + k_layerTile - 1) / k_layerTile;
    std::vector<std::uint32_t> tileLayers(std::size_t(tilesX) * std::size_t(tilesY), 0);  // layers so far
    std::vector<std::uint32_t> layerOf(stars.size());
    std::vector<std::uint32_t> layerRows;  // written rows per layer
    for (std::size_t i = 0; i < stars.size(); ++i) {
        const GpuStar& g = stars[i];
        const int tx0 = g.written[0] / k_layerTile, tx1 = (g.written[2] - 1) / k_layerTile;
        const int ty0 = g.written[1] / k_layerTile, ty1 = (g.written[3] - 1) / k_layerTile;
        std::uint32_t layer = 0;
        for (int ty = ty0; ty <= ty1; ++ty)
            for (int tx = tx0; tx <= tx1; ++tx)
                layer = std::max(layer, tileLayers[std::size_t(ty) * std::size_t(tilesX) + std::size_t(tx)]);
        for (int ty = ty0; ty <= ty1; ++ty)
            for (int tx = tx0; tx <= tx1; ++tx)
                tileLayers[std::size_t(ty) * std::size_t(tilesX) + std::size_t(tx)] = layer + 1;
        layerOf[i] = layer;
        if (layerRows.size() <= layer) layerRows.resize(layer + 1, 0);
        layerRows[layer] += std::uint32_t(g.written[3] - g.written[1]);
    }
    std::vector<std::uint32_t> layerFirst(layerRows.size() + 1, 0);
    for (std::size_t l = 0; l < layerRows.size(); ++l) layerFirst[l + 1] = layerFirst[l] + layerRows[l];
    std::vector<std::uint32_t> drawTasks(2 * std::size_t(layerFirst.back()));  // (point, y) pairs
    {
        std::vector<std::uint32_t> next(layerFirst.begin(), layerFirst.end() - 1);
        for (std::size_t i = 0; i < stars.size(); ++i)
            for (int y = stars[i].written[1]; y < stars[i].written[3]; ++y) {
                const std::size_t t = next[layerOf[i]]++;
                drawTasks[2 * t] = std::uint32_t(i);
                drawTasks[2 * t + 1] = std::uint32_t(y);
            }
    }
    if (m_profiling) m_stats.binSeconds = seconds(start) - m_stats.pointSetupSeconds;

    // The footprints' shapes are the largest buffer: refused with a reason where a shader's
    // storage block cannot hold them (the driver's GL_MAX_SHADER_STORAGE_BLOCK_SIZE), rather
    // than an out-of-memory error after the passes.
    GLint64 maxBlock = 0;
    glGetInteger64v(GL_MAX_SHADER_STORAGE_BLOCK_SIZE, &maxBlock);
    if (maxBlock > 0 && shapeCount * 2 * sizeof(float) > std::size_t(maxBlock))
        throw Error("the stars' GPU drawing needs " + std::to_string(shapeCount * 2 * sizeof(float)) +
                    " bytes for " + std::to_string(stars.size()) + " footprints of " +
                    std::to_string(shapeCount) + " pixels, more than a shader storage block holds (" +
                    std::to_string(maxBlock) + "); draw the stars on the CPU (--cpu-stars)");

    Buffers& b = *m_buffers;
    upload(b.stars, b.capacity[0], stars);
    reserve(b.weights, b.capacity[1], stars.size() * 4 * sizeof(float));
    upload(b.rowTasks, b.capacity[2], rowTasks);
    reserve(b.rowSums, b.capacity[3], rows * 2 * sizeof(float));
    upload(b.ceilingTasks, b.capacity[4], ceilingTasks);
    reserve(b.rowLost, b.capacity[5], ceilingRows * 2 * sizeof(float));
    upload(b.drawTasks, b.capacity[6], drawTasks);
    reserve(b.shapes, b.capacity[7], shapeCount * 2 * sizeof(float));
    reserve(b.rowExtents, b.capacity[8], rows * 2 * sizeof(std::int32_t));
    m_stats.points = stars.size();
    m_stats.rows = rows;
    m_stats.layers = layerRows.size();
    m_stats.drawRows = drawTasks.size() / 2;
    m_stats.pixels = shapeCount;
    if (m_profiling) {
        glFinish();
        m_stats.uploadSeconds = seconds(start) - m_stats.pointSetupSeconds - m_stats.binSeconds;
    }
    m_stats.setupSeconds = seconds(start);

    const Programs& p = programs(view.rays.get());
    // A linear view's parameters: |det rayBasis| (linear_point_rays.glsl).
    const glm::vec4 parameters = view.rays ? view.rays->shaderParameters()
                                           : glm::vec4(float(std::abs(glm::determinant(view.rayBasis))), 0, 0, 0);
    const glm::mat3 basis(view.rayBasis);
    const float pixelArea = float((2.0 / view.width) * (2.0 / view.height));
    auto use = [&](const gl::ComputeProgram& program, std::size_t count) {
        program.use();
        glUniform2i(program.uniform("u_size"), view.width, view.height);
        glUniform4f(program.uniform("u_parameters"), parameters.x, parameters.y, parameters.z, parameters.w);
        glUniform1f(program.uniform("u_pixelArea"), pixelArea);
        glUniform1ui(program.uniform("u_count"), GLuint(count));
        glUniform1ui(program.uniform("u_first"), 0u);
        glUniform1i(program.uniform("u_premultiply"), premultiplyCoverage ? 1 : 0);
        glUniform1i(program.uniform("u_channels"), layout.channels);
        glUniform1i(program.uniform("u_firstRow"), layout.firstRow);
        if (!view.rays) glUniformMatrix3fv(program.uniform("u_rayBasis"), 1, GL_FALSE, &basis[0][0]);
    };
    b.stars.bindStorage(0);
    b.weights.bindStorage(1);
    b.rowSums.bindStorage(3);
    b.shapes.bindStorage(4);
    b.rowExtents.bindStorage(5);
    frame.bindStorage(7);
    frame.bindStorage(6);  // point_images.comp's FrameRgba: the same buffer
    auto groups = [](std::size_t n) { return (n + k_localSize - 1) / k_localSize; };
    // With profiling, each pass waited for and timed (GpuPointImageStats::passSeconds).
    auto passStart = std::chrono::steady_clock::now();
    auto timed = [&](int pass) {
        if (!m_profiling) return;
        glFinish();
        m_stats.passSeconds[pass] = seconds(passStart);
        passStart = std::chrono::steady_clock::now();
    };
    b.rowTasks.bindStorage(2);
    use(p.pass[0], rows);  // ROW_SUMS
    dispatchGroups(groups(rows));
    glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT);
    timed(0);
    use(p.pass[1], stars.size());  // WEIGHTS
    dispatchGroups(groups(stars.size()));
    glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT);
    timed(1);
    if (ceilingRows > 0) {
        b.ceilingTasks.bindStorage(2);
        b.rowLost.bindStorage(3);
        use(p.pass[2], ceilingRows);  // ROW_LOST
        dispatchGroups(groups(ceilingRows));
        glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT);
        timed(2);
        use(p.pass[3], stars.size());  // LOST
        dispatchGroups(groups(stars.size()));
        glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT);
        timed(3);
    }
    // DRAW, a layer at a time, each after the last.
    b.drawTasks.bindStorage(2);
    use(p.pass[4], 0);
    for (std::size_t l = 0; l + 1 < layerFirst.size(); ++l) {
        const GLuint count = layerFirst[l + 1] - layerFirst[l];
        glUniform1ui(p.pass[4].uniform("u_first"), layerFirst[l]);
        glUniform1ui(p.pass[4].uniform("u_count"), count);
        dispatchGroups(groups(count));
        glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT);
    }
    glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT | GL_BUFFER_UPDATE_BARRIER_BIT |
                    GL_PIXEL_BUFFER_BARRIER_BIT);
    timed(4);
    if (const GLenum e = glGetError(); e != GL_NO_ERROR)
        throw Error(gl::errorMessage(e) + " while drawing " + std::to_string(stars.size()) + " stars on the GPU");
}

}  // namespace dustdome::render
