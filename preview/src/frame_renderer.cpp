#include "dustdome/preview/frame_renderer.h"

#include "dustdome/base/check.h"
#include "dustdome/fisheye/cube.h"
#include "dustdome/fisheye/domemaster_rays.h"
#include "dustdome/render/cpu_renderer.h"
#include "dustdome/render/cube_render.h"

#include <glm/matrix.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>

namespace dustdome::preview {

FrameQuality qualityLevel(int fullFaceSize, const render::MarchSettings& refined, int level) {
    FrameQuality q;
    q.march = refined;
    q.march.stepVoxels = refined.stepVoxels * double(1 << level);
    q.faceSize = std::max(16, fullFaceSize >> level);
    return q;
}

FrameRenderer::FrameRenderer() = default;

void FrameRenderer::ensureTexture(int width, int height) {
    if (m_texture.id() && width == m_width && height == m_height) return;
    GLuint id = 0;
    glCreateTextures(GL_TEXTURE_2D, 1, &id);
    glTextureStorage2D(id, 1, GL_RGBA32F, width, height);
    glTextureParameteri(id, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    glTextureParameteri(id, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTextureParameteri(id, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTextureParameteri(id, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    m_texture = gl::Texture(id);
    m_width = width;
    m_height = height;
}

void FrameRenderer::setShaderSourceRoot(const std::filesystem::path& root) {
    m_renderer.setShaderSourceRoot(root);
    m_resampler.setShaderSourceRoot(root);
}

void FrameRenderer::finishDome(const image::CubeMap& cube, const fisheye::DomemasterSpec& dome) {
    const gl::Texture cubeTexture = fisheye::uploadCubeMap(cube);
    const std::size_t bytes = std::size_t(dome.size) * std::size_t(dome.size) * 4 * sizeof(float);
    if (bytes != m_pixelBytes) {
        m_pixels = gl::Buffer::ofSize(bytes, GL_DYNAMIC_COPY);
        m_pixelBytes = bytes;
    }
    m_resampler.dispatch(cubeTexture.id(), dome, fisheye::ResampleOptions{}, m_pixels);
    ensureTexture(dome.size, dome.size);
    // The resampler's buffer (row-major RGBA float, top row first) becomes the texture through
    // a pixel-unpack copy, without leaving the GPU.
    glMemoryBarrier(GL_PIXEL_BUFFER_BARRIER_BIT | GL_TEXTURE_UPDATE_BARRIER_BIT);
    glBindBuffer(GL_PIXEL_UNPACK_BUFFER, m_pixels.id());
    glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
    glTextureSubImage2D(m_texture.id(), 0, 0, 0, dome.size, dome.size, GL_RGBA, GL_FLOAT, nullptr);
    glBindBuffer(GL_PIXEL_UNPACK_BUFFER, 0);
}

fisheye::DomemasterSpec FrameRenderer::directSpec(const fisheye::DomemasterSpec& dome, int faceSize) {
    fisheye::DomemasterSpec spec = dome;
    const double scale = double(faceSize) / double(fisheye::fullResolutionFaceSize(dome));
    spec.size = std::max(16, std::min(dome.size, int(std::lround(dome.size * scale))));
    spec.rimFeather = dome.rimFeather * double(spec.size) / double(dome.size);
    return spec;
}

render::View FrameRenderer::directView(const render::RenderCamera& camera, const fisheye::DomemasterSpec& spec) {
    // Dome space turned to the camera by the tilt (fisheye/domemaster.h: dome = domeFromCamera * camera).
    return fisheye::domemasterView(camera, spec);
}

void FrameRenderer::finishDirect(const image::Image& img, const fisheye::DomemasterSpec& dome) {
    // As the resampler's output: premultiplied RGBA, alpha the circle's coverage of the pixel
    // (fisheye::rimAlpha); the ray through the pixel centre gives the colour.
    const int n = dome.size;
    std::vector<float> rgba(std::size_t(n) * std::size_t(n) * 4, 0.0f);
    for (int y = 0; y < n; ++y)
        for (int x = 0; x < n; ++x) {
            const float a = float(fisheye::rimAlpha(dome, {x + 0.5, y + 0.5}));
            const std::size_t i = std::size_t(y) * std::size_t(n) + std::size_t(x);
            for (std::size_t c = 0; c < 3; ++c) rgba[4 * i + c] = a * img.at(x, y, c);
            rgba[4 * i + 3] = a;
        }
    ensureTexture(n, n);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
    glTextureSubImage2D(m_texture.id(), 0, 0, 0, n, n, GL_RGBA, GL_FLOAT, rgba.data());
}

void FrameRenderer::finishPerspective(const image::Image& img) {
    const int width = img.width, height = img.height;
    std::vector<float> rgba(std::size_t(width) * std::size_t(height) * 4, 1.0f);
    const std::size_t n = img.channelCount();
    for (std::size_t i = 0; i < std::size_t(width) * std::size_t(height); ++i)
        for (std::size_t c = 0; c < 3; ++c) rgba[4 * i + c] = img.pixels[n * i + c];
    ensureTexture(width, height);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
    glTextureSubImage2D(m_texture.id(), 0, 0, 0, width, height, GL_RGBA, GL_FLOAT, rgba.data());
}

namespace {
render::MarchSettings withStars(render::MarchSettings s) {
    s.drawStars = true;
    return s;
}
}  // namespace

void FrameRenderer::planTiles(Job& job, const std::vector<image::PixelRect>& regions,
                              int tileSize) const {
    // combineMultires (cpu_renderer.cpp; paper 000 section 4.2) mixes level j's pixels with their
    // neighbours: a 2x2 box down and a bilinear up per level, so a pixel's value depends on level-0
    // pixels up to 2^L - 1 away for L levels. Tiles aligned to 2^L and rendered with a 2^L margin
    // (clipped to the region the blocking render uses) therefore give that render's pixels exactly;
    // without multires every pixel is independent and the margin is 0.
    const int levels = job.settings.multiresLevels;
    const int align = 1 << levels;
    const int margin = levels > 0 ? align : 0;
    const int step = std::max(align, (std::max(tileSize, 1) + align - 1) / align * align);
    job.tilesLeft.assign(regions.size(), 0);
    for (std::size_t v = 0; v < regions.size(); ++v) {
        const image::PixelRect& r = regions[v];
        if (r.empty()) continue;
        for (int y = r.y0 / step * step; y < r.y1; y += step)
            for (int x = r.x0 / step * step; x < r.x1; x += step) {
                Tile t;
                t.view = int(v);
                t.keep = {std::max(x, r.x0), std::max(y, r.y0), std::min(x + step, r.x1),
                          std::min(y + step, r.y1)};
                t.rendered = {
                    std::max(t.keep.x0 - margin, r.x0), std::max(t.keep.y0 - margin, r.y0),
                    std::min(t.keep.x1 + margin, r.x1), std::min(t.keep.y1 + margin, r.y1)};
                job.tiles.push_back(t);
                ++job.tilesLeft[v];
            }
    }
}

void FrameRenderer::beginDome(const render::RenderScene& scene, const render::RenderCamera& camera,
                              const fisheye::DomemasterSpec& dome, int faceSize,
                              const render::MarchSettings& settings, int tileSize) {
    dome.validate();
    auto job = std::make_unique<Job>();
    job->scene = &scene;
    job->settings = settings;
    job->settings.drawStars = false;
    job->drawStars = settings.drawStars;
    if (m_domePath == DomePath::Direct) {
        job->direct = true;
        job->spec = directSpec(dome, faceSize);
        job->views.push_back(directView(camera, job->spec));
        job->images.emplace_back(job->spec.size, job->spec.size, std::vector<std::string>{"R", "G", "B"});
        planTiles(*job, {job->views[0].region}, tileSize);
        m_job = std::move(job);
        return;
    }
    job->dome = true;
    job->spec = dome;
    // As renderDome: the cube in dome space, each face limited to what the dome samples.
    const glm::dmat3 cubeToCamera = glm::transpose(fisheye::domeFromCamera(dome));
    const auto needed = fisheye::neededFaceRects(dome.fovDegrees, faceSize);
    std::vector<image::PixelRect> regions(needed.begin(), needed.end());
    for (image::CubeFace f : image::k_cubeFaces) {
        job->views.push_back(render::cubeFaceView(camera, cubeToCamera, f, faceSize));
        job->views.back().region = needed[std::size_t(f)];
        job->images.emplace_back(faceSize, faceSize, std::vector<std::string>{"R", "G", "B"});
    }
    planTiles(*job, regions, tileSize);
    m_job = std::move(job);
}

void FrameRenderer::beginPerspective(const render::RenderScene& scene,
                                     const render::RenderCamera& camera, double fovYDegrees,
                                     int width, int height, const render::MarchSettings& settings,
                                     int tileSize) {
    auto job = std::make_unique<Job>();
    job->scene = &scene;
    job->settings = settings;
    job->settings.drawStars = false;
    job->drawStars = settings.drawStars;
    job->views.push_back(render::perspectiveView(camera, fovYDegrees, width, height));
    job->images.emplace_back(width, height, std::vector<std::string>{"R", "G", "B"});
    planTiles(*job, {job->views[0].region}, tileSize);
    m_job = std::move(job);
}

int FrameRenderer::tilesDone() const {
    return m_job ? int(m_job->next) : 0;
}
int FrameRenderer::tileCount() const {
    return m_job ? int(m_job->tiles.size()) : 0;
}

bool FrameRenderer::refine(double budgetSeconds) {
    DD_CHECK(m_job);
    using Clock = std::chrono::steady_clock;
    const auto start = Clock::now();
    Job& job = *m_job;
    try {
        if (job.next == job.tiles.size()) {
            // All tiles done: the frame, in a call of its own, so that one call costs about the
            // budget or the finish (upload and resample), not both.
            if (job.dome) {
                image::CubeMap cube;
                cube.size = job.images[0].width;
                for (std::size_t f = 0; f < 6; ++f) cube.faces[f] = std::move(job.images[f]);
                finishDome(cube, job.spec);
            } else if (job.direct) {
                finishDirect(job.images[0], job.spec);
            } else {
                finishPerspective(job.images[0]);
            }
            m_job.reset();
            return true;
        }
        do {
            const Tile& t = job.tiles[job.next];
            render::View view = job.views[std::size_t(t.view)];
            view.region = t.rendered;
            const image::Image part = m_renderer.render(*job.scene, view, job.settings);
            image::Image& out = job.images[std::size_t(t.view)];
            for (int y = t.keep.y0; y < t.keep.y1; ++y)
                for (int x = t.keep.x0; x < t.keep.x1; ++x)
                    for (std::size_t c = 0; c < 3; ++c) out.at(x, y, c) = part.at(x, y, c);
            // A star's footprint spans tiles, and finding its transmittance is a CPU march: the
            // stars are added once the view's last tile is in, over its whole region, after the
            // march as in GpuRenderer::render (the same sums in the same order).
            if (--job.tilesLeft[std::size_t(t.view)] == 0 && job.drawStars)
                render::drawStarsCpu(*job.scene, job.views[std::size_t(t.view)],
                                     withStars(job.settings), out);
            ++job.next;
        } while (job.next < job.tiles.size() &&
                 std::chrono::duration<double>(Clock::now() - start).count() < budgetSeconds);
    } catch (...) {
        m_job.reset();
        throw;
    }
    return false;
}

void FrameRenderer::renderDome(const render::RenderScene& scene, const render::RenderCamera& camera,
                               const fisheye::DomemasterSpec& dome, int faceSize,
                               const render::MarchSettings& settings) {
    m_job.reset();
    dome.validate();
    if (m_domePath == DomePath::Direct) {
        const fisheye::DomemasterSpec spec = directSpec(dome, faceSize);
        finishDirect(m_renderer.render(scene, directView(camera, spec), settings), spec);
        return;
    }
    // As `dustdome still --view dome`: the cube is in dome space, turned by the tilt
    // (fisheye/domemaster.h: dome = domeFromCamera * camera).
    const glm::dmat3 cubeToCamera = glm::transpose(fisheye::domeFromCamera(dome));
    const image::CubeMap cube = render::renderCube(
        scene, camera, cubeToCamera, faceSize, fisheye::neededFaceRects(dome.fovDegrees, faceSize),
        settings, &m_renderer);
    finishDome(cube, dome);
}

void FrameRenderer::renderPerspective(const render::RenderScene& scene,
                                      const render::RenderCamera& camera, double fovYDegrees,
                                      int width, int height,
                                      const render::MarchSettings& settings) {
    m_job.reset();
    const render::View view = render::perspectiveView(camera, fovYDegrees, width, height);
    finishPerspective(m_renderer.render(scene, view, settings));
}

image::Image FrameRenderer::readBack() const {
    image::Image img(m_width, m_height, {"R", "G", "B", "A"});
    glPixelStorei(GL_PACK_ALIGNMENT, 4);
    glGetTextureImage(m_texture.id(), 0, GL_RGBA, GL_FLOAT,
                      GLsizei(img.pixels.size() * sizeof(float)), img.pixels.data());
    return img;
}

}  // namespace dustdome::preview
