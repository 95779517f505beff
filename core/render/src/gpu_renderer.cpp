#include "dustdome/render/gpu_renderer.h"

#include "dustdome/base/check.h"
#include "dustdome/base/error.h"
#include "dustdome/base/hash.h"
#include "dustdome/gl/buffer.h"
#include "dustdome/gl/shader.h"
#include "dustdome/render/channel_table.h"
#include "dustdome/render/cpu_renderer.h"
#include "dustdome/render/multiple_scattering.h"
#include "dustdome/gl/error.h"
#include "lit_volume.h"
#include "march_shared.h"

#include <glm/gtc/type_ptr.hpp>
#include <glm/mat3x3.hpp>

#include <algorithm>
#include <cmath>
#include <array>
#include <map>
#include <numbers>
#include <optional>
#include <string>
#include <tuple>

namespace dustdome::render_shaders {
std::span<const EmbeddedFile> embeddedFiles();
}
namespace dustdome::optics_shaders {
std::span<const EmbeddedFile> embeddedFiles();  // the table's μ grid (optics/table_mu.glsl)
}

namespace dustdome::render {

namespace {

// The RGBA texels of an image's rectangle (at least 3 channels; alpha 1 where it has none), row
// by row, as glTextureSubImage* takes them.
std::vector<float> rgbaTexels(const image::Image& img, const image::PixelRect& rect) {
    DD_CHECK(img.channelCount() >= 3 && rect.x0 >= 0 && rect.y0 >= 0 && rect.x1 <= img.width && rect.y1 <= img.height);
    const int w = rect.x1 - rect.x0, h = rect.y1 - rect.y0;
    const std::size_t channels = img.channelCount();
    std::vector<float> rgba(std::size_t(w) * std::size_t(h) * 4);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            for (std::size_t c = 0; c < 4; ++c)
                rgba[(std::size_t(y) * std::size_t(w) + std::size_t(x)) * 4 + c] =
                    c < channels ? img.at(rect.x0 + x, rect.y0 + y, c) : 1.0f;
    return rgba;
}

// The occupancy blocks that bake.comp bakes (its u_blocks): those whose 3³ block neighbourhood
// holds dust, x | y << 10 | z << 20 in blocks. On llvmpipe a test per voxel in the shader cost as
// much as skipping saved (both sides of a branch run), so the bake's work is only dispatched for
// these (docs/performance.md "The lit volume").
std::vector<std::uint32_t> occupiedBlocks(const volumes::DustGrid& occupancy) {
    const volumes::GridDims& b = occupancy.dims();
    DD_CHECK(b.nx <= 1024 && b.ny <= 1024 && b.nz <= 1024);
    std::vector<std::uint32_t> blocks;
    for (int z = 0; z < b.nz; ++z)
        for (int y = 0; y < b.ny; ++y)
            for (int x = 0; x < b.nx; ++x)
                if (occupancy.at(x, y, z) > 0.0f)
                    blocks.push_back(std::uint32_t(x) | std::uint32_t(y) << 10 | std::uint32_t(z) << 20);
    return blocks;
}

gl::Texture makeTexture(GLenum target) {
    GLuint id = 0;
    glCreateTextures(target, 1, &id);
    return gl::Texture(id);
}

void setFilter(GLuint tex, GLint filter) {
    glTextureParameteri(tex, GL_TEXTURE_MIN_FILTER, filter);
    glTextureParameteri(tex, GL_TEXTURE_MAG_FILTER, filter);
    glTextureParameteri(tex, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTextureParameteri(tex, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    glTextureParameteri(tex, GL_TEXTURE_WRAP_R, GL_CLAMP_TO_EDGE);
}

// A 3D texture of one or three float channels; linear filtering gives the trilinear sampling of
// volumes::Grid (voxel centres at texel centres, clamped to the edge voxels).
template <typename T>
gl::Texture upload3D(const volumes::Grid<T>& grid, GLint filter) {
    const volumes::GridDims& n = grid.dims();
    gl::Texture tex = makeTexture(GL_TEXTURE_3D);
    const bool rgb = !std::is_same_v<T, float>;
    glTextureStorage3D(tex.id(), 1, rgb ? GL_RGB32F : GL_R32F, n.nx, n.ny, n.nz);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
    glTextureSubImage3D(tex.id(), 0, 0, 0, 0, n.nx, n.ny, n.nz, rgb ? GL_RGB : GL_RED, GL_FLOAT,
                        grid.values().data());
    setFilter(tex.id(), filter);
    return tex;
}

// Interleaves up to four grids of one pyramid level into one float texture (missing channels are
// zero), so that one trilinear fetch reads all four: trilinear filtering is per channel, so each
// channel samples exactly as its own R32F texture would.
gl::Texture uploadPacked(const std::array<const volumes::DustGrid*, 4>& grids) {
    const volumes::DustGrid* first = nullptr;
    for (const volumes::DustGrid* g : grids)
        if (g) {
            first = g;
            break;
        }
    DD_CHECK(first != nullptr);
    const volumes::GridDims& n = first->dims();
    const std::size_t count = std::size_t(n.nx) * std::size_t(n.ny) * std::size_t(n.nz);
    // Only as many channels as the last grid given, as R32F, RG32F or RGBA32F (a one-star pass's
    // dust and depth are RG32F, half the memory). Not RGB32F: its 12-byte texels made the
    // two-star kernel 12% slower on llvmpipe than RGBA32F (docs/performance.md "Render").
    std::size_t channels = 0;
    for (std::size_t c = 0; c < 4; ++c)
        if (grids[c]) channels = c + 1;
    if (channels == 3) channels = 4;
    std::vector<float> texels(count * channels, 0.0f);
    for (std::size_t c = 0; c < channels; ++c) {
        if (!grids[c]) continue;
        DD_CHECK(grids[c]->dims().nx == n.nx && grids[c]->dims().ny == n.ny && grids[c]->dims().nz == n.nz);
        const float* v = grids[c]->values().data();
        for (std::size_t i = 0; i < count; ++i) texels[i * channels + c] = v[i];
    }
    static constexpr GLenum k_internal[4] = {GL_R32F, GL_RG32F, GL_RGB32F, GL_RGBA32F};
    static constexpr GLenum k_format[4] = {GL_RED, GL_RG, GL_RGB, GL_RGBA};
    gl::Texture tex = makeTexture(GL_TEXTURE_3D);
    glTextureStorage3D(tex.id(), 1, k_internal[channels - 1], n.nx, n.ny, n.nz);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
    glTextureSubImage3D(tex.id(), 0, 0, 0, 0, n.nx, n.ny, n.nz, k_format[channels - 1], GL_FLOAT, texels.data());
    setFilter(tex.id(), GL_LINEAR);
    return tex;
}

}  // namespace

struct GpuRenderer::Impl {
    gl::ShaderLibrary library{
        {gl_shaders::embeddedFiles(), optics_shaders::embeddedFiles(), render_shaders::embeddedFiles()}};
    // One march program per (stars in the pass, emission, multiple scattering as march.comp's
    // HAS_MULTIPLE, exact source, the view's ray generator's shader), compiled when first needed;
    // one bake program per star count and multiple scattering (folded into the first pass's lit
    // volume).
    std::map<std::tuple<int, bool, bool, bool, std::string>, gl::ComputeProgram> marchPrograms;
    std::map<std::pair<int, bool>, gl::ComputeProgram> bakePrograms;

    const gl::ComputeProgram& marchProgram(int stars, bool withEmission, bool withMultiple, bool exact,
                                           const RayGenerator* rays) {
        const auto key = std::tuple{stars, withEmission, withMultiple, exact, rays ? std::string(rays->shaderName()) : std::string()};
        auto it = marchPrograms.find(key);
        if (it == marchPrograms.end()) {
            const gl::ShaderDefines defines{{"NUM_STARS", std::to_string(stars)},
                                            {"HAS_EMISSION", withEmission ? "1" : "0"},
                                            {"HAS_MULTIPLE", withMultiple ? "1" : "0"},
                                            {"EXACT_SOURCE", exact ? "1" : "0"}};
            it = marchPrograms.emplace(key, gl::ComputeProgram(library, "render/march.comp", defines, raysAliases(rays))).first;
        }
        return it->second;
    }
    // A program that generates the view's rays (march.comp, background.comp) includes
    // render/rays.glsl, which a view with a RayGenerator replaces with its own.
    gl::ShaderAliases raysAliases(const RayGenerator* rays) {
        gl::ShaderAliases aliases;
        if (rays) {
            library.addSet(rays->shaderFiles());
            aliases.push_back({"render/rays.glsl", std::string(rays->shaderName())});
        }
        return aliases;
    }
    // render/background.comp per ray generator's shader.
    std::map<std::string, gl::ComputeProgram> backgroundPrograms;
    const gl::ComputeProgram& backgroundProgram(const RayGenerator* rays) {
        const std::string raysFile = rays ? std::string(rays->shaderName()) : std::string();
        auto it = backgroundPrograms.find(raysFile);
        if (it == backgroundPrograms.end())
            it = backgroundPrograms.emplace(raysFile, gl::ComputeProgram(library, "render/background.comp", {}, raysAliases(rays))).first;
        return it->second;
    }
    // RenderScene::background's R, G, B as an RGBA32F texture (GL_LINEAR, REPEAT in u,
    // CLAMP_TO_EDGE in v: march_shared.glsl backgroundCoordinate), uploaded when an image of
    // another generation comes.
    gl::Texture background;
    std::uint64_t backgroundGeneration = 0;
    void uploadBackground(const image::Image& bg) {
        if (background.id() && backgroundGeneration == bg.generation.value()) return;
        DD_CHECK(bg.width >= 1 && bg.height >= 1);
        const std::vector<float> rgba = rgbaTexels(bg, {0, 0, bg.width, bg.height});
        background = makeTexture(GL_TEXTURE_2D);
        glTextureStorage2D(background.id(), 1, GL_RGBA32F, bg.width, bg.height);
        glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
        glPixelStorei(GL_UNPACK_ROW_LENGTH, 0);
        glTextureSubImage2D(background.id(), 0, 0, 0, bg.width, bg.height, GL_RGBA, GL_FLOAT, rgba.data());
        setFilter(background.id(), GL_LINEAR);
        glTextureParameteri(background.id(), GL_TEXTURE_WRAP_S, GL_REPEAT);
        glTextureParameteri(background.id(), GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
        backgroundGeneration = bg.generation.value();
    }
    const gl::ComputeProgram& bakeProgram(int stars, bool withMultiple) {
        auto it = bakePrograms.find({stars, withMultiple});
        if (it == bakePrograms.end())
            it = bakePrograms.emplace(std::pair{stars, withMultiple},
                                      gl::ComputeProgram(library, "render/bake.comp",
                                                                {{"NUM_STARS", std::to_string(stars)},
                                                                 {"HAS_MULTIPLE", withMultiple ? "1" : "0"},
                                                                 {"BLOCK_EDGE", std::to_string(k_occupancyBlock)}})).first;
        return it->second;
    }

    // Every upload is keyed by the content generation of what it holds (base/generation.h), never
    // by an address: a grid freed and another allocated in its place is a new grid.
    struct LevelTextures {
        std::uint64_t dust = 0;  // the level's dust generation
        gl::Texture occupancy;
        glm::dvec3 occupancyBlock{1.0};
        gl::Buffer occupiedBlocks;  // bake.comp's u_blocks (occupiedBlocks)
        int occupiedBlockCount = 0;
    };
    // The lit volume of one level and pass (bake.comp), baked again when what it depends on
    // changes: the camera's position, the pass's stars, the dust, the optics, the table.
    struct LitTextures {
        std::uint64_t key = 0;
        gl::Texture texture;  // RGBA32F
        // The dust generation whose empty blocks the textures hold cleared (the floor, σ 0):
        // the bake writes the occupied blocks only.
        std::uint64_t clearedDust = 0;
        volumes::GridDims dims;
        LitScales scales;
    };
    std::map<std::pair<int, int>, LitTextures> lits;  // by (level, pass)
    double storedRatio = 0.0;     // the channel table's largest T/τ_V (1 + β k_c τ_V)
    double saturationSlope = 0.0;  // β of the table (litSaturationSlope)
    // The dust and the depths of one pass's stars at one level (march.comp's u_dustDepth,
    // u_depths1, u_depths2), re-packed when the dust or the pass's stars change.
    struct PassTextures {
        std::uint64_t dust = 0;
        std::vector<std::uint64_t> stars;  // the depth grids' generations
        gl::Texture dustDepth, depths1, depths2;
    };
    std::vector<LevelTextures> levels;
    std::map<std::pair<int, int>, PassTextures> passes;  // by (level, pass)
    std::uint64_t emissionGeneration = 0;
    gl::Texture emission;
    // The multiple scattering's moments per channel (RGBA32F), uploaded when a new solution comes.
    std::uint64_t multipleGeneration = 0;
    std::array<gl::Texture, 3> multiple;
    std::uint64_t tableGeneration = 0;
    // T_c(τ_V, μ) = S(k_c τ_V, μ), RGBA32F, for the extinction ratios tableK.
    gl::Texture table;
    glm::vec3 tableK{0.0f};
    std::shared_ptr<const ChannelTable> channelTable;  // what table holds
    gl::Texture dummy3D;  // bound to unused sampler units

    // The march's output images per level, sized to the rendered region and kept between renders
    // (allocating and clearing them cost llvmpipe more than an empty march).
    struct Target {
        gl::Texture radiance, transmittance;
        int width = 0, height = 0;
    };
    std::vector<Target> targets;
    std::vector<float> readback;

    Target& target(int level, int width, int height) {
        if (int(targets.size()) <= level) targets.resize(std::size_t(level) + 1);
        Target& t = targets[std::size_t(level)];
        if (t.width != width || t.height != height) {
            t.radiance = makeTexture(GL_TEXTURE_2D);
            glTextureStorage2D(t.radiance.id(), 1, GL_RGBA32F, width, height);
            t.transmittance = makeTexture(GL_TEXTURE_2D);
            glTextureStorage2D(t.transmittance.id(), 1, GL_RGBA32F, width, height);
            t.width = width;
            t.height = height;
        }
        return t;
    }
    // The passes' sum per level (region-sized RGBA32F), when a frame has more than one pass.
    struct Sum {
        gl::Texture texture;
        int width = 0, height = 0;
    };
    // Entry `level` of one of these lists, (re)allocated as a width x height RGBA32F texture.
    static Sum& sized(std::vector<Sum>& list, int level, int width, int height) {
        if (int(list.size()) <= level) list.resize(std::size_t(level) + 1);
        Sum& s = list[std::size_t(level)];
        if (s.width != width || s.height != height) {
            s.texture = makeTexture(GL_TEXTURE_2D);
            glTextureStorage2D(s.texture.id(), 1, GL_RGBA32F, width, height);
            s.width = width;
            s.height = height;
        }
        return s;
    }
    std::vector<Sum> sums;
    Sum& sum(int level, int width, int height) { return sized(sums, level, width, height); }
    // The multires combination's images per level (render/multires.comp): D_j for j >= 1, the
    // combined level 0 at index 0, each sized to where it can be non-zero.
    std::vector<Sum> combined;
    Sum& combination(int level, int width, int height) { return sized(combined, level, width, height); }
    std::optional<gl::ComputeProgram> multiresProgram;  // render/multires.comp
    std::optional<gl::ComputeProgram> addProgram;  // render/add_image.comp
    // sum = pass (the first pass) or sum + pass over the w x h texels.
    void addPass(const gl::Texture& pass, const Sum& s, int w, int h, bool first) {
        if (w == 0 || h == 0) return;
        if (first) {
            glCopyImageSubData(pass.id(), GL_TEXTURE_2D, 0, 0, 0, 0, s.texture.id(), GL_TEXTURE_2D, 0, 0, 0, 0, w, h, 1);
        } else {
            if (!addProgram) addProgram.emplace(library, "render/add_image.comp");
            addProgram->use();
            glBindImageTexture(2, pass.id(), 0, GL_FALSE, 0, GL_READ_ONLY, GL_RGBA32F);
            glBindImageTexture(3, s.texture.id(), 0, GL_FALSE, 0, GL_READ_WRITE, GL_RGBA32F);
            glUniform2i(addProgram->uniform("u_size"), w, h);
            glDispatchCompute(GLuint((w + 7) / 8), GLuint((h + 7) / 8), 1);
        }
        glMemoryBarrier(GL_SHADER_IMAGE_ACCESS_BARRIER_BIT | GL_TEXTURE_UPDATE_BARRIER_BIT | GL_TEXTURE_FETCH_BARRIER_BIT);
    }
    // The RGB of texels [0, w) x [0, h) of a region-sized RGBA32F texture, read back into `img`
    // at rect's corner (rect: where the texture lies in the view's image, w x h).
    void readInto(GLuint tex, const image::PixelRect& rect, image::Image& img) {
        const int w = rect.x1 - rect.x0, h = rect.y1 - rect.y0;
        readback.resize(std::size_t(w) * std::size_t(h) * 4);
        glGetTextureSubImage(tex, 0, 0, 0, 0, w, h, 1, GL_RGBA, GL_FLOAT,
                             GLsizei(readback.size() * sizeof(float)), readback.data());
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x)
                for (std::size_t c = 0; c < 3; ++c)
                    img.at(rect.x0 + x, rect.y0 + y, c) = readback[(std::size_t(y) * std::size_t(w) + std::size_t(x)) * 4 + c];
    }
};

GpuRenderer::GpuRenderer() : m_impl(std::make_unique<Impl>()) {
    m_impl->dummy3D = makeTexture(GL_TEXTURE_3D);
    glTextureStorage3D(m_impl->dummy3D.id(), 1, GL_RGBA32F, 1, 1, 1);
    const float zero[4] = {0, 0, 0, 0};
    glTextureSubImage3D(m_impl->dummy3D.id(), 0, 0, 0, 0, 1, 1, 1, GL_RGBA, GL_FLOAT, zero);
}

GpuRenderer::~GpuRenderer() = default;

const ChannelTable* GpuRenderer::channelTable() const { return m_impl->channelTable.get(); }

void GpuRenderer::setShaderSourceRoot(const std::filesystem::path& root) {
    m_impl->library.setSourceRoot(root);
    m_impl->marchPrograms.clear();
    m_impl->backgroundPrograms.clear();
    m_impl->bakePrograms.clear();
    m_impl->addProgram.reset();
    m_impl->multiresProgram.reset();
}

image::Image GpuRenderer::render(const RenderScene& scene, const View& view,
                                 const MarchSettings& settings) {
    const Marched marched = march(scene, view, settings);
    // Only the texture's rectangle comes back (the region, and with multires levels the pixels
    // around it that the combination's up-sampling reaches, as on the CPU).
    image::Image img(view.width, view.height, {"R", "G", "B"});
    m_impl->readInto(marched.texture, marched.rect, img);
    if (const GLenum err = glGetError(); err != GL_NO_ERROR)
        throw Error("render: " + gl::errorMessage(err) + " reading the ray-caster's image back");
    if (settings.drawStars) drawStarsCpu(scene, view, settings, img);
    return img;
}

void GpuRenderer::renderIntoCubeFace(const RenderScene& scene, const View& view, const MarchSettings& settings,
                                     unsigned cubeTexture, int face, const image::PixelRect& keep) {
    DD_CHECK(!settings.drawStars);
    DD_CHECK(keep.x0 >= view.region.x0 && keep.y0 >= view.region.y0 && keep.x1 <= view.region.x1 &&
             keep.y1 <= view.region.y1);
    const Marched marched = march(scene, view, settings);
    const image::PixelRect& r = marched.rect;  // holds the region
    if (keep.empty()) return;
    // GPU to GPU (GL 4.5 §18.3.3): the march's RGBA32F texels as they are.
    glCopyImageSubData(marched.texture, GL_TEXTURE_2D, 0, keep.x0 - r.x0, keep.y0 - r.y0, 0, cubeTexture,
                       GL_TEXTURE_CUBE_MAP, 0, keep.x0, keep.y0, face, keep.x1 - keep.x0, keep.y1 - keep.y0, 1);
    if (const GLenum err = glGetError(); err != GL_NO_ERROR)
        throw Error("render: " + gl::errorMessage(err) + " writing a cube face");
}

void writeImageRect(unsigned texture, int layer, const image::Image& img, const image::PixelRect& rect) {
    DD_CHECK(img.channelCount() >= 3 && rect.x0 >= 0 && rect.y0 >= 0 && rect.x1 <= img.width && rect.y1 <= img.height);
    if (rect.empty()) return;
    const int w = rect.x1 - rect.x0, h = rect.y1 - rect.y0;
    const std::vector<float> rgba = rgbaTexels(img, rect);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
    glPixelStorei(GL_UNPACK_ROW_LENGTH, 0);
    glTextureSubImage3D(texture, 0, rect.x0, rect.y0, layer, w, h, 1, GL_RGBA, GL_FLOAT, rgba.data());
}

GpuRenderer::Marched GpuRenderer::march(const RenderScene& scene, const View& view,
                                        const MarchSettings& settings) {
    scene.validate();
    Impl& m = *m_impl;
    const int levelCount = settings.multiresLevels + 1;
    if (levelCount > scene.dust->levelCount())
        throw Error("render: " + std::to_string(settings.multiresLevels) +
                    " multires levels asked for, but the dust pyramid has only " +
                    std::to_string(scene.dust->levelCount() - 1) + " coarser levels");

    // Uploads, only for content not seen before.
    if (int(m.levels.size()) < levelCount) m.levels.resize(std::size_t(levelCount));
    for (int i = 0; i < levelCount; ++i) {
        const volumes::DustGrid& dust = scene.dust->level(i);
        Impl::LevelTextures& t = m.levels[std::size_t(i)];
        if (t.dust == dust.generation()) continue;
        const volumes::DustGrid occupancy = occupancyGrid(dust, k_occupancyBlock);
        t.occupancy = upload3D(occupancy, GL_NEAREST);
        const std::vector<std::uint32_t> blocks = occupiedBlocks(occupancy);
        t.occupiedBlockCount = int(blocks.size());
        t.occupiedBlocks = blocks.empty() ? gl::Buffer() : gl::Buffer::withData(std::span<const std::uint32_t>(blocks));
        t.occupancyBlock = dust.voxelSize() * double(k_occupancyBlock);
        t.dust = dust.generation();
    }
    const int passCount = std::max(1, int(scene.stars.size() + k_starsPerPass - 1) / k_starsPerPass);
    for (int level = 0; level < levelCount; ++level)
        for (int pass = 0; pass < passCount; ++pass) {
            const std::size_t first = std::size_t(pass * k_starsPerPass);
            const std::size_t count = std::min(std::size_t(k_starsPerPass), scene.stars.size() - std::min(first, scene.stars.size()));
            const volumes::DustGrid& dust = scene.dust->level(level);
            std::vector<std::uint64_t> stars;
            for (std::size_t s = 0; s < count; ++s)
                stars.push_back(scene.stars[first + s].illumination->level(level).generation());
            Impl::PassTextures& p = m.passes[{level, pass}];
            if (p.dustDepth.id() && p.dust == dust.generation() && p.stars == stars) continue;
            auto depth = [&](std::size_t s) -> const volumes::DustGrid* {
                return s < count ? &scene.stars[first + s].illumination->level(level) : nullptr;
            };
            // The dust is uploaded again with each pass's depths (counted as a volume upload).
            p.dustDepth = uploadPacked({&dust, depth(0), depth(1), depth(2)});
            p.depths1 = count > 3 ? uploadPacked({depth(3), depth(4), depth(5), depth(6)}) : gl::Texture();
            p.depths2 = count > 7 ? uploadPacked({depth(7), nullptr, nullptr, nullptr}) : gl::Texture();
            p.dust = dust.generation();
            p.stars = std::move(stars);
            ++m_stats.volumeUploads;
            m_stats.depthUploads += int(count);
        }
    const std::uint64_t emissionGeneration = scene.emission ? scene.emission->generation() : 0;
    if (m.emissionGeneration != emissionGeneration) {
        m.emissionGeneration = emissionGeneration;
        m.emission = scene.emission ? upload3D(*scene.emission, GL_LINEAR) : gl::Texture();
        if (scene.emission) ++m_stats.volumeUploads;
    }
    const std::uint64_t multipleGeneration = scene.multipleScattering ? scene.multipleScattering->generation.value() : 0;
    if (m.multipleGeneration != multipleGeneration) {
        m.multipleGeneration = multipleGeneration;
        for (std::size_t c = 0; c < 3; ++c) {
            m.multiple[c] = gl::Texture();
            if (!scene.multipleScattering) continue;
            const volumes::Grid<glm::vec4>& g = scene.multipleScattering->moments[c];
            m.multiple[c] = makeTexture(GL_TEXTURE_3D);
            glTextureStorage3D(m.multiple[c].id(), 1, GL_RGBA32F, g.dims().nx, g.dims().ny, g.dims().nz);
            glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
            glTextureSubImage3D(m.multiple[c].id(), 0, 0, 0, 0, g.dims().nx, g.dims().ny, g.dims().nz, GL_RGBA, GL_FLOAT,
                                g.values().data());
            setFilter(m.multiple[c].id(), GL_LINEAR);
        }
        if (scene.multipleScattering) ++m_stats.multipleScatteringUploads;
    }
    const RenderOptics& o = scene.optics;
    const glm::vec3 k(float(o.extinctionRatio.r), float(o.extinctionRatio.g), float(o.extinctionRatio.b));
    if (m.tableGeneration != scene.optics.table->generation()) {
        m.tableGeneration = scene.optics.table->generation();
        m.table.reset();
        ++m_stats.tableUploads;
    }
    if (!m.table.id() || k != m.tableK) {
        // T_c(τ_V, μ) = S(k_c τ_V, μ) on one uniform grid in τ_V (channel_table.h), so that
        // march.comp finds a sample's row with one multiply. The exact row search it replaced
        // (every channel's nodes merged) cost 27% of the kernel on llvmpipe; the grid's
        // interpolation error is measured exactly and kept in the stats.
        GLint maxSize = 0;
        glGetIntegerv(GL_MAX_TEXTURE_SIZE, &maxSize);
        const std::array<double, 3> kc{double(k.x), double(k.y), double(k.z)};
        m.channelTable = std::make_shared<const ChannelTable>(makeChannelTable(*o.table, kc, std::max(2, int(maxSize))));
        const ChannelTable& ct = *m.channelTable;
        // The largest value the lit volume's bake can store before its scale (litScales).
        m.saturationSlope = litSaturationSlope(*o.table);
        m.storedRatio = maxStoredRatio(ct, m.saturationSlope, kc);
        m.table = makeTexture(GL_TEXTURE_2D);
        glTextureStorage2D(m.table.id(), 1, GL_RGBA32F, ct.muBins, ct.rows);
        glTextureSubImage2D(m.table.id(), 0, 0, 0, ct.muBins, ct.rows, GL_RGBA, GL_FLOAT, ct.rgba.data());
        setFilter(m.table.id(), GL_LINEAR);
        m.tableK = k;
        ++m_stats.tableResamples;
    }

    // march.comp carries the camera ray's V-band depth D; channel c's transmittance is
    // exp(−k_c D / a − k_c τ_interstellar). The ray stops at the D where every channel's is below
    // settings.minTransmittance: D > (−ln T_min − k_c τ_is) a / k_c for every c.
    const double invAlbedo = 1.0 / std::max(o.albedo, march::k_minAlbedo);
    const glm::dvec3 kd(o.extinctionRatio.r, o.extinctionRatio.g, o.extinctionRatio.b);
    const double terminationDepth =
        march::terminationDepth(settings.minTransmittance, kd, o.albedo, o.interstellarDepthV);
    double interstellar[3];
    for (int c = 0; c < 3; ++c) interstellar[c] = std::exp(-kd[c] * o.interstellarDepthV);
    const glm::dvec3 cam = view.camera.position;
    // Each level's radiance on the GPU (region-sized: the march's target with one pass, else the
    // passes' sum); level 0's target keeps its transmittance for the background.
    std::vector<GLuint> levelTextures;
    for (int level = 0; level < levelCount; ++level) {
        const View lv = levelView(view, level);
        const volumes::DustGrid& dust = scene.dust->level(level);
        const int w = std::max(0, lv.region.x1 - lv.region.x0), h = std::max(0, lv.region.y1 - lv.region.y0);
        // The march writes every pixel of the region; the images start at zero outside it.
        Impl::Target& target = m.target(level, std::max(w, 1), std::max(h, 1));
        glBindImageTexture(0, target.radiance.id(), 0, GL_FALSE, 0, GL_READ_WRITE, GL_RGBA32F);
        glBindImageTexture(1, target.transmittance.id(), 0, GL_FALSE, 0, GL_READ_WRITE, GL_RGBA32F);

        // With several passes their images are summed on the GPU, in pass order (as the CPU
        // added them before, so the sum is the same floats).
        if (passCount > 1) m.sum(level, std::max(w, 1), std::max(h, 1));
        levelTextures.push_back(passCount > 1 ? m.sums[std::size_t(level)].texture.id() : target.radiance.id());
        for (int pass = 0; pass < passCount; ++pass) {
            const bool emission = pass == 0 && m.emission.id();
            const bool multiple = pass == 0 && scene.multipleScattering;
            const int first = pass * k_starsPerPass;
            const int count = std::max(0, std::min(k_starsPerPass, int(scene.stars.size()) - first));
            // The lit volume at level 0, unless the exact per-sample source is asked for (or there
            // are no stars to light it). The multires levels march the exact source: their
            // images enter the combination as differences of nearly equal images
            // (combineMultires), which the lit volume's error would dominate (docs/rendering.md
            // "The lit volume"), and at a quarter of the pixels and half the samples per level
            // they cost an eighth of level 0 or less.
            const bool exact = settings.exactSource || count == 0 || level > 0;
            const Impl::PassTextures& tex = m.passes.at({level, pass});
            // What the march (and the bake) read of the optics, the table and the pass's stars.
            auto setSource = [&](const gl::ComputeProgram& prog) {
                auto loc = [&](const char* name) { return prog.uniform(name); };
                glUniform3fv(loc("u_k"), 1, glm::value_ptr(k));
                glUniform1f(loc("u_densityScale"), float(o.densityScale));
                glUniform1f(loc("u_invAlbedo"), float(invAlbedo));
                glUniform1f(loc("u_tableInvStep"), float(1.0 / m.channelTable->step));
                glUniform1f(loc("u_tableLastRow"), float(m.channelTable->rows - 1));
                glUniform1f(loc("u_tableInvRows"), 1.0f / float(m.channelTable->rows));
                glUniform1f(loc("u_tableMuEdgeGap"), float(m.channelTable->muEdgeGap));
                const optics::TableMuStretchRange muRange = optics::tableMuStretchRange(m.channelTable->muEdgeGap);
                glUniform1f(loc("u_tableMuLo"), float(muRange.lo));
                glUniform1f(loc("u_tableMuInvSpan"), float(muRange.invSpan));
                const glm::vec3 boxOrigin(dust.box().origin - cam);
                glUniform3fv(loc("u_boxOrigin"), 1, glm::value_ptr(boxOrigin));
                glUniform1f(loc("u_voxelLength"), float(dust.voxelLength()));
                for (int s = 0; s < count; ++s) {
                    const RenderStar& star = scene.stars[std::size_t(first + s)];
                    const std::string i = "[" + std::to_string(s) + "]";
                    glUniform3fv(loc(("u_starPos" + i).c_str()), 1, glm::value_ptr(glm::vec3(star.position - cam)));
                    // Φ_c / (4π): paper 000 eq. 2's flux without its 1/r² (star_light.glsl),
                    // times the interstellar extinction in front of the nebula.
                    const glm::vec3 flux(float(star.luminosity.r * 0.25 / std::numbers::pi * interstellar[0]),
                                         float(star.luminosity.g * 0.25 / std::numbers::pi * interstellar[1]),
                                         float(star.luminosity.b * 0.25 / std::numbers::pi * interstellar[2]));
                    glUniform3fv(loc(("u_starFlux" + i).c_str()), 1, glm::value_ptr(flux));
                }
                glBindTextureUnit(0, tex.dustDepth.id());
                glBindTextureUnit(2, m.table.id());
                glBindTextureUnit(4, tex.depths1.id() ? tex.depths1.id() : m.dummy3D.id());
                glBindTextureUnit(5, tex.depths2.id() ? tex.depths2.id() : m.dummy3D.id());
            };
            // The multiple scattering's moments (multiple_source.glsl), for the bake and the march.
            auto setMultiple = [&](const gl::ComputeProgram& prog) {
                for (int c = 0; c < 3; ++c) glBindTextureUnit(GLuint(7 + c), m.multiple[std::size_t(c)].id());
                const volumes::Box& mbox = scene.multipleScattering->moments[0].box();
                glUniform3fv(prog.uniform("u_multipleBoxOrigin"), 1, glm::value_ptr(glm::vec3(mbox.origin - cam)));
                glUniform3fv(prog.uniform("u_multipleInvBoxSize"), 1, glm::value_ptr(glm::vec3(1.0 / mbox.size)));
                glUniform1f(prog.uniform("u_multipleG"), float(scene.multipleScattering->g));
            };
            Impl::LitTextures* lit = nullptr;
            if (!exact) {
                // Baked once per camera position (every face and tile of a frame shares it),
                // and again when anything it holds changes.
                StableHash key;
                key.add(cam.x).add(cam.y).add(cam.z).add(dust.generation());
                for (int s = first; s < first + count; ++s) {
                    const RenderStar& star = scene.stars[std::size_t(s)];
                    key.add(star.position.x).add(star.position.y).add(star.position.z)
                        .add(star.luminosity.r).add(star.luminosity.g).add(star.luminosity.b)
                        .add(star.illumination->level(level).generation());
                }
                key.add(o.densityScale).add(o.albedo).add(o.interstellarDepthV)
                    .add(o.extinctionRatio.r).add(o.extinctionRatio.g).add(o.extinctionRatio.b)
                    .add(m.tableGeneration);
                // The first pass's volume holds the multiple scattering too, weighted for the
                // march's step (bake.comp).
                if (multiple) key.add(scene.multipleScattering->generation.value()).add(settings.stepVoxels);
                lit = &m.lits[{level, pass}];
                if (!lit->texture.id() || lit->key != key.value()) {
                    const volumes::GridDims& n = dust.dims();
                    if (!lit->texture.id() || !(lit->dims == n)) {
                        lit->texture = makeTexture(GL_TEXTURE_3D);
                        glTextureStorage3D(lit->texture.id(), 1, GL_RGBA32F, n.nx, n.ny, n.nz);
                        setFilter(lit->texture.id(), GL_LINEAR);
                        lit->dims = n;
                        lit->clearedDust = 0;
                    }
                    if (lit->clearedDust != dust.generation()) {
                        // What the bake does not write: the voxels of the blocks without dust
                        // around, which the march skips (bake.comp), as the per-voxel test in the
                        // bake stored them before: the floor and σ 0.
                        const float floor[4] = {float(march::k_litLogFloor), float(march::k_litLogFloor),
                                                float(march::k_litLogFloor), 0.0f};
                        glClearTexImage(lit->texture.id(), 0, GL_RGBA, GL_FLOAT, floor);
                        lit->clearedDust = dust.generation();
                    }
                    const double step = settings.stepVoxels * dust.voxelLength();
                    lit->scales = litScales(scene, level, {first, count}, m.storedRatio, m.saturationSlope, step);
                    const gl::ComputeProgram& bake = m.bakeProgram(count, multiple);
                    bake.use();
                    setSource(bake);
                    if (multiple) {
                        setMultiple(bake);
                        glUniform1f(bake.uniform("u_step"), float(step));
                        glUniform3f(bake.uniform("u_interstellarTransmittance"), float(interstellar[0]),
                                    float(interstellar[1]), float(interstellar[2]));
                    }
                    glUniform3i(bake.uniform("u_dims"), n.nx, n.ny, n.nz);
                    glUniform3fv(bake.uniform("u_voxelSize"), 1, glm::value_ptr(glm::vec3(dust.voxelSize())));
                    glUniform1f(bake.uniform("u_logScale"), lit->scales.logScale);
                    const glm::vec3 saturation = glm::vec3(m.saturationSlope * dust.voxelLength()) * k;
                    glUniform3fv(bake.uniform("u_saturation"), 1, glm::value_ptr(saturation));
                    const Impl::LevelTextures& lt = m.levels[std::size_t(level)];
                    glUniform1i(bake.uniform("u_blockCount"), lt.occupiedBlockCount);
                    if (lt.occupiedBlocks.id()) lt.occupiedBlocks.bindStorage(0);
                    glBindImageTexture(0, lit->texture.id(), 0, GL_TRUE, 0, GL_WRITE_ONLY, GL_RGBA32F);
                    // One work group per occupied block, in rows of at most 65535 (GL 4.5's
                    // guaranteed GL_MAX_COMPUTE_WORK_GROUP_COUNT).
                    const int groups = lt.occupiedBlockCount, row = std::min(groups, 65535);
                    if (groups > 0) glDispatchCompute(GLuint(row), GLuint((groups + row - 1) / row), 1);
                    glMemoryBarrier(GL_TEXTURE_FETCH_BARRIER_BIT | GL_SHADER_IMAGE_ACCESS_BARRIER_BIT);
                    lit->key = key.value();
                    ++m_stats.litBakes;
                    // The march's outputs again in image units 0 and 1.
                    glBindImageTexture(0, target.radiance.id(), 0, GL_FALSE, 0, GL_READ_WRITE, GL_RGBA32F);
                    glBindImageTexture(1, target.transmittance.id(), 0, GL_FALSE, 0, GL_READ_WRITE, GL_RGBA32F);
                }
            }
            if (w == 0 || h == 0) continue;
            // One march program over the region; zoneSplit as march.comp's u_zoneSplit.
            // The lit program reads the multiple scattering from the lit volume; the exact one,
            // beside it (the zones) or without it, from the moments at every sample (march.comp's
            // HAS_MULTIPLE; the lit volume keeps no copy of its multiply scattered part alone for
            // the zones: 16 bytes more per voxel, docs/rendering.md "The lit volume").
            auto march = [&](bool exactProgram, int zoneSplit) {
                const bool withMultiple = multiple && exactProgram;
                const gl::ComputeProgram& prog = m.marchProgram(count, emission, withMultiple, exactProgram, lv.rays.get());
                prog.use();
                setSource(prog);
                auto loc = [&](const char* name) { return prog.uniform(name); };
                glUniform3fv(loc("u_interstellar"), 1, glm::value_ptr(k * float(o.interstellarDepthV)));
                glUniform3f(loc("u_emissionScale"), float(o.emissionScale.r), float(o.emissionScale.g),
                            float(o.emissionScale.b));
                glUniform1f(loc("u_terminationDepth"), float(terminationDepth));
                glUniform1i(loc("u_zoneSplit"), zoneSplit);
                glUniform1i(loc("u_jitter"), jittersLevel(settings, level) ? 1 : 0);
                glUniform1f(loc("u_starZone"), float(litStarZone(dust, settings)));
                glUniform1f(loc("u_cameraZone"), float(litCameraZone(dust, settings)));
                glUniform1i(loc("u_zoneStars"), count);
                if (lit) {
                    glUniform1f(loc("u_logScale"), lit->scales.logScale);
                    const glm::vec3 saturation = glm::vec3(m.saturationSlope * dust.voxelLength()) * k;
                    glUniform3fv(loc("u_saturation"), 1, glm::value_ptr(saturation));
                }
                const glm::mat3 basis(lv.rayBasis);
                glUniformMatrix3fv(loc("u_rayBasis"), 1, GL_FALSE, glm::value_ptr(basis));
                const glm::vec4 rayParameters = lv.rays ? lv.rays->shaderParameters() : glm::vec4(0.0f);
                glUniform4fv(loc("u_rayParameters"), 1, glm::value_ptr(rayParameters));
                glUniform2i(loc("u_size"), lv.width, lv.height);
                glUniform4i(loc("u_region"), lv.region.x0, lv.region.y0, lv.region.x1, lv.region.y1);
                glUniform3fv(loc("u_boxSize"), 1, glm::value_ptr(glm::vec3(dust.box().size)));
                const glm::dvec3 block = m.levels[std::size_t(level)].occupancyBlock;
                glUniform3fv(loc("u_blockSize"), 1, glm::value_ptr(glm::vec3(block)));
                glUniform1f(loc("u_minBlockEdge"), float(std::min({block.x, block.y, block.z})));
                glUniform1f(loc("u_step"), float(settings.stepVoxels * dust.voxelLength()));
                glBindTextureUnit(1, emission ? m.emission.id() : m.dummy3D.id());
                glBindTextureUnit(3, m.levels[std::size_t(level)].occupancy.id());
                glBindTextureUnit(6, lit ? lit->texture.id() : m.dummy3D.id());
                if (withMultiple) setMultiple(prog);
                glDispatchCompute(GLuint((w + 7) / 8), GLuint((h + 7) / 8), 1);
                ++m_stats.dispatches;
            };
            if (lit) {
                // The exact zones' rays and every ray's part near the camera, then the lit
                // volume's rest of them (march.comp's u_zoneSplit).
                march(true, 2);
                glMemoryBarrier(GL_SHADER_IMAGE_ACCESS_BARRIER_BIT);
                march(false, 1);
            } else {
                march(true, 0);
            }
            glMemoryBarrier(GL_TEXTURE_UPDATE_BARRIER_BIT | GL_SHADER_IMAGE_ACCESS_BARRIER_BIT);
            if (passCount > 1) m.addPass(target.radiance, m.sums[std::size_t(level)], w, h, pass == 0);
        }
    }
    const GLenum err = glGetError();
    if (err != GL_NO_ERROR) throw Error("render: " + gl::errorMessage(err) + " in the ray-caster");
    const int w0 = std::max(0, view.region.x1 - view.region.x0), h0 = std::max(0, view.region.y1 - view.region.y0);
    if (w0 == 0 || h0 == 0) return {levelTextures[0], {}};
    Marched out{levelTextures[0], view.region};
    if (levelCount > 1) out = combineLevels(view, levelTextures);
    if (scene.background) {
        // The background seen through the dust, added in place on the GPU after the levels'
        // combination (render/background.comp; compositeBackground's twin), in the region only:
        // every pass marched the same extinction, and level 0's target holds it.
        m.uploadBackground(*scene.background);
        const gl::ComputeProgram& prog = m.backgroundProgram(view.rays.get());
        prog.use();
        const glm::mat3 basis(view.rayBasis);
        glUniformMatrix3fv(prog.uniform("u_rayBasis"), 1, GL_FALSE, glm::value_ptr(basis));
        const glm::vec4 rayParameters = view.rays ? view.rays->shaderParameters() : glm::vec4(0.0f);
        glUniform4fv(prog.uniform("u_rayParameters"), 1, glm::value_ptr(rayParameters));
        glUniform2i(prog.uniform("u_size"), view.width, view.height);
        glUniform4i(prog.uniform("u_region"), view.region.x0, view.region.y0, view.region.x1, view.region.y1);
        glUniform2i(prog.uniform("u_radianceOrigin"), out.rect.x0, out.rect.y0);
        glUniform1f(prog.uniform("u_gain"), float(scene.backgroundGain));
        glBindImageTexture(2, m.targets[0].transmittance.id(), 0, GL_FALSE, 0, GL_READ_ONLY, GL_RGBA32F);
        glBindImageTexture(3, out.texture, 0, GL_FALSE, 0, GL_READ_WRITE, GL_RGBA32F);
        glBindTextureUnit(0, m.background.id());
        glDispatchCompute(GLuint((w0 + 7) / 8), GLuint((h0 + 7) / 8), 1);
        glMemoryBarrier(GL_SHADER_IMAGE_ACCESS_BARRIER_BIT | GL_TEXTURE_UPDATE_BARRIER_BIT | GL_TEXTURE_FETCH_BARRIER_BIT);
        ++m_stats.dispatches;
        if (const GLenum bgErr = glGetError(); bgErr != GL_NO_ERROR)
            throw Error("render: " + gl::errorMessage(bgErr) + " compositing the background");
    }
    return out;
}

GpuRenderer::Marched GpuRenderer::combineLevels(const View& view, const std::vector<unsigned>& levelTextures) {
    Impl& m = *m_impl;
    if (!m.multiresProgram) m.multiresProgram.emplace(m.library, "render/multires.comp");
    const gl::ComputeProgram& prog = *m.multiresProgram;
    prog.use();
    auto loc = [&](const char* name) { return prog.uniform(name); };
    auto rect = [&](const char* name, const image::PixelRect& r) { glUniform4i(loc(name), r.x0, r.y0, r.x1, r.y1); };
    const int n = int(levelTextures.size()) - 1;
    // Where D_j can be non-zero: level j's region, and where up(D_{j+1}) reaches (a coarse texel
    // i weighs in fine pixels 2i − 1 ... 2i + 2, multires.comp's up), within the level's image.
    image::PixelRect coarserRect{};  // of D_{j+1}
    GLuint coarser = 0;
    for (int j = n; j >= 0; --j) {
        const View lv = levelView(view, j);
        image::PixelRect r = lv.region;
        if (!coarserRect.empty())
            r = {std::max(0, std::min(r.x0, 2 * coarserRect.x0 - 1)), std::max(0, std::min(r.y0, 2 * coarserRect.y0 - 1)),
                 std::min(lv.width, std::max(r.x1, 2 * coarserRect.x1 + 1)),
                 std::min(lv.height, std::max(r.y1, 2 * coarserRect.y1 + 1))};
        const int w = r.x1 - r.x0, h = r.y1 - r.y0;
        Impl::Sum& target = m.combination(j, std::max(w, 1), std::max(h, 1));
        glUniform2i(loc("u_size"), lv.width, lv.height);
        rect("u_levelRect", lv.region);
        glBindImageTexture(2, levelTextures[std::size_t(j)], 0, GL_FALSE, 0, GL_READ_ONLY, GL_RGBA32F);
        if (j > 0) {
            const View fv = levelView(view, j - 1);
            glUniform2i(loc("u_finerSize"), fv.width, fv.height);
            rect("u_finerRect", fv.region);
            glBindImageTexture(3, levelTextures[std::size_t(j - 1)], 0, GL_FALSE, 0, GL_READ_ONLY, GL_RGBA32F);
        } else {
            glBindImageTexture(3, levelTextures[0], 0, GL_FALSE, 0, GL_READ_ONLY, GL_RGBA32F);  // unused
        }
        const View cv = levelView(view, std::min(j + 1, n));
        glUniform2i(loc("u_coarserSize"), cv.width, cv.height);
        rect("u_coarserRect", coarserRect);
        glBindImageTexture(4, coarser ? coarser : levelTextures[0], 0, GL_FALSE, 0, GL_READ_ONLY, GL_RGBA32F);
        glBindImageTexture(5, target.texture.id(), 0, GL_FALSE, 0, GL_WRITE_ONLY, GL_RGBA32F);
        rect("u_outRect", r);
        glUniform1i(loc("u_final"), j == 0 ? 1 : 0);
        if (w > 0 && h > 0) glDispatchCompute(GLuint((w + 7) / 8), GLuint((h + 7) / 8), 1);
        glMemoryBarrier(GL_SHADER_IMAGE_ACCESS_BARRIER_BIT | GL_TEXTURE_UPDATE_BARRIER_BIT | GL_TEXTURE_FETCH_BARRIER_BIT);
        coarserRect = w > 0 && h > 0 ? r : image::PixelRect{};
        coarser = target.texture.id();
    }
    if (const GLenum err = glGetError(); err != GL_NO_ERROR)
        throw Error("render: " + gl::errorMessage(err) + " combining the multires levels");
    return {coarser, coarserRect};
}

}  // namespace dustdome::render
