#include "dustdome/render/gpu_renderer.h"

#include "dustdome/base/check.h"
#include "dustdome/base/error.h"
#include "dustdome/gl/buffer.h"
#include "dustdome/gl/shader.h"
#include "dustdome/render/cpu_renderer.h"

#include <glm/gtc/type_ptr.hpp>
#include <glm/mat3x3.hpp>

#include <algorithm>
#include <cmath>
#include <map>
#include <string>

namespace dustdome::render_shaders {
std::span<const EmbeddedFile> embeddedFiles();
}

namespace dustdome::render {

namespace {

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

// The densest voxel of each block of k³ voxels, dilated by one voxel on every side, because
// trilinear sampling within a block reads the neighbouring block's edge voxels.
volumes::DustGrid occupancy(const volumes::DustGrid& dust, int k) {
    const volumes::GridDims& n = dust.dims();
    const volumes::GridDims b{(n.nx + k - 1) / k, (n.ny + k - 1) / k, (n.nz + k - 1) / k};
    volumes::Box box = dust.box();
    box.size = dust.voxelSize() * glm::dvec3(b.nx * k, b.ny * k, b.nz * k);
    volumes::DustGrid occ(b, box, volumes::MemoryBudget::system(), "occupancy");
    for (int bz = 0; bz < b.nz; ++bz)
        for (int by = 0; by < b.ny; ++by)
            for (int bx = 0; bx < b.nx; ++bx) {
                float m = 0.0f;
                for (int z = std::max(0, bz * k - 1); z < std::min(n.nz, bz * k + k + 1); ++z)
                    for (int y = std::max(0, by * k - 1); y < std::min(n.ny, by * k + k + 1); ++y)
                        for (int x = std::max(0, bx * k - 1); x < std::min(n.nx, bx * k + k + 1); ++x)
                            m = std::max(m, dust.at(x, y, z));
                occ.at(bx, by, bz) = m;
            }
    return occ;
}

}  // namespace

struct GpuRenderer::Impl {
    gl::ShaderLibrary library{{gl_shaders::embeddedFiles(), render_shaders::embeddedFiles()}};
    gl::ComputeProgram march{library, "render/march.comp"};  // MAX_STARS = k_starsPerPass

    struct LevelTextures {
        gl::Texture dust, occupancy;
        glm::dvec3 occupancyBlock{1.0};
    };
    const volumes::DustPyramid* pyramid = nullptr;
    std::vector<LevelTextures> levels;
    const volumes::EmissionGrid* emissionGrid = nullptr;
    gl::Texture emission;
    const optics::ScatteringTable* tableSource = nullptr;
    gl::Texture table;
    // Depth textures by (illumination object, level).
    std::map<std::pair<const volumes::StarIllumination*, int>, gl::Texture> depths;
    gl::Texture dummy3D;  // bound to unused sampler units

    GLint loc(const char* name) const { return march.uniform(name); }
};

GpuRenderer::GpuRenderer() : m_impl(std::make_unique<Impl>()) {
    m_impl->dummy3D = makeTexture(GL_TEXTURE_3D);
    glTextureStorage3D(m_impl->dummy3D.id(), 1, GL_RGB32F, 1, 1, 1);
    const float zero[3] = {0, 0, 0};
    glTextureSubImage3D(m_impl->dummy3D.id(), 0, 0, 0, 0, 1, 1, 1, GL_RGB, GL_FLOAT, zero);
}

GpuRenderer::~GpuRenderer() = default;

image::Image GpuRenderer::render(const RenderScene& scene, const View& view,
                                 const MarchSettings& settings) {
    scene.validate();
    Impl& m = *m_impl;
    const int levelCount = settings.multiresLevels + 1;
    if (levelCount > scene.dust->levelCount())
        throw Error("render: " + std::to_string(settings.multiresLevels) +
                    " multires levels asked for, but the dust pyramid has only " +
                    std::to_string(scene.dust->levelCount() - 1) + " coarser levels");

    // Uploads, only for objects not seen before.
    if (m.pyramid != scene.dust) {
        m.levels.clear();
        m.depths.clear();
        m.pyramid = scene.dust;
    }
    for (int i = int(m.levels.size()); i < levelCount; ++i) {
        const volumes::DustGrid& dust = scene.dust->level(i);
        Impl::LevelTextures t;
        t.dust = upload3D(dust, GL_LINEAR);
        const volumes::DustGrid occ = occupancy(dust, k_occupancyBlock);
        t.occupancy = upload3D(occ, GL_NEAREST);
        t.occupancyBlock = dust.voxelSize() * double(k_occupancyBlock);
        m.levels.push_back(std::move(t));
        ++m_stats.volumeUploads;
    }
    if (m.emissionGrid != scene.emission) {
        m.emissionGrid = scene.emission;
        m.emission = scene.emission ? upload3D(*scene.emission, GL_LINEAR) : gl::Texture();
        if (scene.emission) ++m_stats.volumeUploads;
    }
    if (m.tableSource != scene.optics.table) {
        const optics::ScatteringTable& t = *scene.optics.table;
        m.table = makeTexture(GL_TEXTURE_2D);
        glTextureStorage2D(m.table.id(), 1, GL_R32F, t.grid().muBins, t.grid().tauCount);
        glTextureSubImage2D(m.table.id(), 0, 0, 0, t.grid().muBins, t.grid().tauCount, GL_RED,
                            GL_FLOAT, t.values().data());
        setFilter(m.table.id(), GL_LINEAR);
        m.tableSource = scene.optics.table;
        ++m_stats.tableUploads;
    }
    for (const RenderStar& star : scene.stars)
        for (int i = 0; i < levelCount; ++i) {
            auto& tex = m.depths[{star.illumination, i}];
            if (!tex.id()) {
                tex = upload3D(star.illumination->level(i), GL_LINEAR);
                ++m_stats.depthUploads;
            }
        }

    m.march.use();
    const RenderOptics& o = scene.optics;
    const glm::dvec3 cam = view.camera.position;
    const glm::vec3 k(float(o.extinctionRatio.r), float(o.extinctionRatio.g), float(o.extinctionRatio.b));
    glUniform3fv(m.loc("u_k"), 1, glm::value_ptr(k));
    glUniform3fv(m.loc("u_interstellar"), 1, glm::value_ptr(k * float(o.interstellarDepthV)));
    glUniform1f(m.loc("u_densityScale"), float(o.densityScale));
    glUniform3f(m.loc("u_emissionScale"), float(o.emissionScale.r), float(o.emissionScale.g),
                float(o.emissionScale.b));
    glUniform1f(m.loc("u_invAlbedo"), float(1.0 / std::max(o.albedo, 1e-6)));
    glUniform1f(m.loc("u_minTransmittance"), float(settings.minTransmittance));
    const optics::TableGrid& tg = o.table->grid();
    glUniform2f(m.loc("u_tableTau"), float(tg.tauMin), float(tg.tauMax));
    glUniform2i(m.loc("u_tableSize"), tg.muBins, tg.tauCount);
    glBindTextureUnit(2, m.table.id());

    std::vector<image::Image> images;
    image::Image transmittance;
    for (int level = 0; level < levelCount; ++level) {
        const View lv = levelView(view, level);
        const volumes::DustGrid& dust = scene.dust->level(level);
        gl::Texture out = makeTexture(GL_TEXTURE_2D);
        glTextureStorage2D(out.id(), 1, GL_RGBA32F, lv.width, lv.height);
        const float clear[4] = {0, 0, 0, 0};
        glClearTexImage(out.id(), 0, GL_RGBA, GL_FLOAT, clear);
        glBindImageTexture(0, out.id(), 0, GL_FALSE, 0, GL_READ_WRITE, GL_RGBA32F);
        gl::Texture transmittanceTex = makeTexture(GL_TEXTURE_2D);
        glTextureStorage2D(transmittanceTex.id(), 1, GL_RGBA32F, lv.width, lv.height);
        glClearTexImage(transmittanceTex.id(), 0, GL_RGBA, GL_FLOAT, clear);
        glBindImageTexture(1, transmittanceTex.id(), 0, GL_FALSE, 0, GL_WRITE_ONLY, GL_RGBA32F);

        const glm::mat3 basis(lv.rayBasis);
        glUniformMatrix3fv(m.loc("u_rayBasis"), 1, GL_FALSE, glm::value_ptr(basis));
        glUniform2i(m.loc("u_size"), lv.width, lv.height);
        glUniform4i(m.loc("u_region"), lv.region.x0, lv.region.y0, lv.region.x1, lv.region.y1);
        const glm::vec3 boxOrigin(dust.box().origin - cam);
        glUniform3fv(m.loc("u_boxOrigin"), 1, glm::value_ptr(boxOrigin));
        glUniform3fv(m.loc("u_boxSize"), 1, glm::value_ptr(glm::vec3(dust.box().size)));
        glUniform1f(m.loc("u_voxelLength"), float(dust.voxelLength()));
        glUniform3fv(m.loc("u_blockSize"), 1, glm::value_ptr(glm::vec3(m.levels[std::size_t(level)].occupancyBlock)));
        glUniform1f(m.loc("u_step"), float(settings.stepVoxels * dust.voxelLength()));
        glBindTextureUnit(0, m.levels[std::size_t(level)].dust.id());
        glBindTextureUnit(3, m.levels[std::size_t(level)].occupancy.id());

        const int passes = std::max(1, int(scene.stars.size() + k_starsPerPass - 1) / k_starsPerPass);
        // Passes add up (superposition); emission is counted in the first only.
        image::Image sum(lv.width, lv.height, {"R", "G", "B"});
        for (int pass = 0; pass < passes; ++pass) {
            const bool emission = pass == 0 && m.emission.id();
            glUniform1i(m.loc("u_hasEmission"), emission ? 1 : 0);
            glBindTextureUnit(1, emission ? m.emission.id() : m.dummy3D.id());
            const int first = pass * k_starsPerPass;
            const int count = std::min(k_starsPerPass, int(scene.stars.size()) - first);
            glUniform1i(m.loc("u_starCount"), std::max(count, 0));
            for (int s = 0; s < k_starsPerPass; ++s) {
                GLuint tex = m.dummy3D.id();
                if (s < count) {
                    const RenderStar& star = scene.stars[std::size_t(first + s)];
                    tex = m.depths[{star.illumination, level}].id();
                    const std::string i = "[" + std::to_string(s) + "]";
                    glUniform3fv(m.loc(("u_starPos" + i).c_str()), 1, glm::value_ptr(glm::vec3(star.position - cam)));
                    const glm::vec3 lum(float(star.luminosity.r), float(star.luminosity.g), float(star.luminosity.b));
                    glUniform3fv(m.loc(("u_starLum" + i).c_str()), 1, glm::value_ptr(lum));
                }
                glBindTextureUnit(GLuint(4 + s), tex);  // u_depth<s>: binding 4 + s (march.comp)
            }
            const int w = lv.region.x1 - lv.region.x0, h = lv.region.y1 - lv.region.y0;
            if (w > 0 && h > 0) {
                glDispatchCompute(GLuint((w + 7) / 8), GLuint((h + 7) / 8), 1);
                ++m_stats.dispatches;
            }
            glMemoryBarrier(GL_TEXTURE_UPDATE_BARRIER_BIT | GL_SHADER_IMAGE_ACCESS_BARRIER_BIT);
            std::vector<float> rgba(std::size_t(lv.width) * std::size_t(lv.height) * 4);
            glGetTextureImage(out.id(), 0, GL_RGBA, GL_FLOAT, GLsizei(rgba.size() * sizeof(float)), rgba.data());
            for (std::size_t p = 0; p < std::size_t(lv.width) * std::size_t(lv.height); ++p)
                for (std::size_t c = 0; c < 3; ++c) sum.pixels[p * 3 + c] += rgba[p * 4 + c];
            glClearTexImage(out.id(), 0, GL_RGBA, GL_FLOAT, clear);
            if (level == 0 && pass == 0 && scene.background) {
                // Every pass marches the same extinction; read it once.
                glGetTextureImage(transmittanceTex.id(), 0, GL_RGBA, GL_FLOAT,
                                  GLsizei(rgba.size() * sizeof(float)), rgba.data());
                transmittance = image::Image(lv.width, lv.height, {"R", "G", "B"});
                for (std::size_t p = 0; p < std::size_t(lv.width) * std::size_t(lv.height); ++p)
                    for (std::size_t c = 0; c < 3; ++c) transmittance.pixels[p * 3 + c] = rgba[p * 4 + c];
            }
        }
        images.push_back(std::move(sum));
    }
    const GLenum err = glGetError();
    if (err != GL_NO_ERROR) throw Error("render: OpenGL error 0x" + std::to_string(err) + " in the ray-caster");
    image::Image img = combineMultires(images);
    if (scene.background) compositeBackground(scene, view, transmittance, img);
    if (settings.drawStars) drawStarsCpu(scene, view, settings, img);
    return img;
}

}  // namespace dustdome::render
