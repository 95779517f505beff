#include "dustdome/sequence/frame_renderer.h"

#include "dustdome/accuracy/path_tracer.h"
#include "dustdome/base/check.h"
#include "dustdome/base/error.h"
#include "dustdome/base/hash.h"
#include "dustdome/base/version.h"
#include "dustdome/color/processors.h"
#include "dustdome/fisheye/cube.h"
#include "dustdome/fisheye/domemaster.h"
#include "dustdome/fisheye/domemaster_rays.h"
#include "dustdome/fisheye/gpu_resample.h"
#include "dustdome/fisheye/resample.h"
#include "dustdome/gl/buffer.h"
#include "dustdome/gl/context.h"
#include "dustdome/fisheye/guides.h"
#include "dustdome/image/display.h"
#include "dustdome/image/jpeg.h"
#include "dustdome/optics/phase_function.h"
#include "dustdome/image/png.h"
#include "dustdome/image/tiff.h"
#include "dustdome/optics/table_cache.h"
#include "dustdome/render/auto_quality.h"
#include "dustdome/render/cpu_renderer.h"
#include "dustdome/render/sky_image.h"
#include "dustdome/render/gpu_point_images.h"
#include "dustdome/render/star_image.h"
#include "dustdome/render/view.h"
#include "dustdome/scene/scene_json.h"
#include "dustdome/sequence/exposure.h"
#include "dustdome/sequence/frames.h"
#include "dustdome/sky/sky.h"
#include "dustdome/timeline/show.h"
#include "dustdome/volumes/volume_io.h"
#include "dustdome/gl/error.h"

#include <glm/matrix.hpp>

#include <algorithm>
#include <map>
#include <chrono>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <limits>
#include <mutex>
#include <numbers>
#include <optional>

namespace dustdome::sequence {

std::string_view toString(FrameView view) {
    switch (view) {
        case FrameView::Dome: return "dome";
        case FrameView::Perspective: return "perspective";
        case FrameView::Cube: return "cube";
    }
    return "dome";
}

namespace {
using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) {
    return std::chrono::duration<double>(Clock::now() - t0).count();
}
std::string hex16(std::uint64_t v) {
    char buf[17];
    std::snprintf(buf, sizeof buf, "%016" PRIx64, v);
    return buf;
}

std::string glString(GLenum name) {
    const GLubyte* s = glGetString(name);
    return s ? reinterpret_cast<const char*>(s) : "";
}

// A tile of a view: the pixels it delivers (keep) and the rectangle it is ray-cast over.
struct Tile {
    int view = 0;
    image::PixelRect keep;
    image::PixelRect rendered;
};

// The tiles that cover each view's kept pixels. combineMultires (cpu_renderer.cpp; paper 000
// section 4.2) mixes level j's pixels with their neighbours: a 2x2 box down and a bilinear up per
// level, so a pixel's value depends on level-0 pixels up to 2^L - 1 away for L levels. A tile
// rendered over its kept pixels widened by a 2^L margin and aligned outward to 2^L (inside the
// view's image, not only its kept region) therefore gives exactly the pixels of the whole image
// rendered at once; without multires every pixel is independent and the margin is 0. The same
// holds for one tile per view: the cube faces' needed rectangles are the whole faces' pixels.
std::vector<Tile> planTiles(const std::vector<render::View>& views,
                            const std::vector<image::PixelRect>& keep, int levels, int tileSize) {
    const int align = 1 << levels;
    const int margin = levels > 0 ? align : 0;
    std::vector<Tile> tiles;
    for (std::size_t v = 0; v < views.size(); ++v) {
        const image::PixelRect& r = keep[v];
        if (r.empty()) continue;
        const int stepX = tileSize > 0 ? std::max(align, (tileSize + align - 1) / align * align)
                                       : std::numeric_limits<int>::max() / 2;
        const int stepY = stepX;
        const int w = views[v].width, h = views[v].height;
        for (int y = tileSize > 0 ? r.y0 / stepY * stepY : r.y0; y < r.y1; y += stepY)
            for (int x = tileSize > 0 ? r.x0 / stepX * stepX : r.x0; x < r.x1; x += stepX) {
                Tile t;
                t.view = int(v);
                t.keep = {std::max(x, r.x0), std::max(y, r.y0), int(std::min<long>(long(x) + stepX, r.x1)),
                          int(std::min<long>(long(y) + stepY, r.y1))};
                // Widened by the margin, aligned outward, clipped to the image.
                t.rendered = {std::max(0, (t.keep.x0 - margin) / align * align),
                              std::max(0, (t.keep.y0 - margin) / align * align),
                              std::min(w, (t.keep.x1 + margin + align - 1) / align * align),
                              std::min(h, (t.keep.y1 + margin + align - 1) / align * align)};
                tiles.push_back(t);
            }
    }
    return tiles;
}

// One headless context per process, shared by every FrameRenderer, each making it current
// before it renders: two contexts on one EGL display would end together (eglTerminate), and the
// GL objects of one are not names in the other.
std::shared_ptr<gl::HeadlessContext> sharedContext() {
    static std::mutex mutex;
    static std::weak_ptr<gl::HeadlessContext> shared;
    std::lock_guard lock(mutex);
    if (std::shared_ptr<gl::HeadlessContext> c = shared.lock()) {
        c->makeCurrent();
        return c;
    }
    std::shared_ptr<gl::HeadlessContext> c(gl::HeadlessContext::create());
    shared = c;
    return c;
}

}  // namespace

struct FrameRenderer::Impl {
    FrameRendererOptions options;
    color::ColorConfig config;
    optics::ScatteringTableCache cache;
    render::ScenePreparer preparer;
    std::shared_ptr<gl::HeadlessContext> context;  // none with useCurrentContext or the CPU
    std::unique_ptr<render::GpuRenderer> gpu;
    std::unique_ptr<fisheye::GpuResampler> resampler;
    std::unique_ptr<render::GpuPointImages> gpuStars;  // null with cpuStars
    // A domemaster's cube faces on the GPU (fisheye::makeCubeTexture), which the ray-caster
    // writes and the resampler reads where they are (issue 19 item 5), kept between frames; the
    // pixels outside the faces' kept rectangles stay zero (cleared when those change).
    gl::Texture cubeFaces;
    int cubeFaceSize = 0;
    std::vector<image::PixelRect> cubeKeep;
    gl::Buffer viewPixels;  // a ray-cast view's rows for the GPU's stars (addViewStars)
    std::size_t viewPixelBytes = 0;
    std::string rendererName = "cpu";

    // The frame being made.
    struct Job {
        std::function<void(int, int)> onTile;  // FrameRequest::onTile
        // The preparer's scene (its volumes and tables live there until the next prepare), less
        // what the request leaves out.
        render::RenderScene sceneStorage;
        const render::RenderScene* scene = nullptr;
        render::MarchSettings settings;              // the frame's (the tiles draw no stars)
        FrameView view = FrameView::Dome;
        bool direct = false;                // a domemaster ray-cast directly
        bool facesOnGpu = false;            // cube faces written into cubeFaces (no images)
        fisheye::DomemasterSpec spec;       // the domemaster (Dome)
        std::vector<render::View> views;    // cube faces in CubeFace order, or one image
        std::vector<image::PixelRect> keep;  // the pixels of each view the frame uses
        std::vector<image::Image> images;
        std::vector<int> tilesLeft;  // per view
        std::vector<Tile> tiles;
        std::vector<render::DistantStar> sky;  // the catalog's stars (docs/sky.md)
        double skyMinRadiance = 0.0;           // where their glare is cut (render::skyMinRadiance)
        double glareCeiling = 0.0;             // the show's stars' (render::PointFootprint)
        // quality: reference: the path tracer's phase function and noise target, and how the
        // views came out.
        std::unique_ptr<optics::PhaseFunction> referencePhase;
        accuracy::NoiseTarget referenceTarget;
        std::optional<ReferenceResult> reference;
        std::size_t next = 0;
        FrameTimings timings;
    };
    std::unique_ptr<Job> job;

    // The last complete frame: on the CPU in `frame`, or on the GPU in `pixels` (the resampler's
    // buffer, row-major RGBA float, top row first).
    image::Image frame;
    bool frameOnGpu = false;
    gl::Buffer pixels;
    std::size_t pixelBytes = 0;
    int frameWidth = 0, frameHeight = 0;
    gl::Texture texture;
    int textureWidth = 0, textureHeight = 0;
    bool textureCurrent = false;
    // The radiance, at exposure 0, that the show's view shows at k_starGlareDisplay of full code
    // value: the ceiling of the stars' glare (render::PointFootprint), per display and view.
    std::map<std::string, double> glareLevels;
    double glareLevel(const scene::SceneState& state) {
        const std::string key = state.output.ocioDisplay + "\n" + state.output.ocioView;
        auto it = glareLevels.find(key);
        if (it == glareLevels.end())
            it = glareLevels.emplace(key, displayLevel(config, state, k_starGlareDisplay)).first;
        return it->second;
    }
    // The last sky catalog read from a file, kept while the show names it.
    std::string skyFile;
    std::optional<sky::StarCatalog> skyFromFile;
    render::MarchSettings settings;
    FrameTimings timings;

    explicit Impl(const FrameRendererOptions& o)
        : options(o), config(color::ColorConfig::select(o.ocioConfig)),
          cache(o.cacheDirectory.empty() ? optics::defaultCacheDirectory() : o.cacheDirectory),
          preparer(cache, 4, o.tableParams) {
        if (o.cpuOnly) return;
        try {
            if (!o.useCurrentContext) context = sharedContext();
            gpu = std::make_unique<render::GpuRenderer>();
            resampler = std::make_unique<fisheye::GpuResampler>();
            if (!o.cpuStars) gpuStars = std::make_unique<render::GpuPointImages>();
            rendererName = glString(GL_VENDOR) + " " + glString(GL_RENDERER);
        } catch (const Error& e) {
            gpuStars.reset();
            resampler.reset();
            gpu.reset();
            context.reset();
            // The GPU is used or the user is told so (issue 17 item 4).
            if (!o.allowCpuFallback || o.useCurrentContext)
                throw Error(std::string(e.what()) +
                            "\nrender on the CPU instead with --cpu (or --allow-cpu-fallback to "
                            "fall back when no GPU context can be made)");
            if (!o.quietFallback)
                std::fprintf(stderr, "dustdome: no GL context, rendering on the CPU: %s\n", e.what());
        }
    }

    ~Impl() {
        if (context) context->makeCurrent();  // the GL objects below go in their context
    }
    void makeCurrent() const {
        if (context) context->makeCurrent();
    }

    scene::QualityPreset quality(const scene::SceneState& s) const {
        return options.quality.value_or(s.quality);
    }

    fisheye::DomemasterSpec domeSpec(const scene::SceneState& s, const FrameRequest& request) const {
        fisheye::DomemasterSpec d{request.domeSize.value_or(options.size.value_or(s.dome.size)),
                                  s.dome.fovDeg, s.dome.tiltDeg};
        d.validate();
        return d;
    }

    image::Image renderTile(const render::View& view, const render::MarchSettings& s) {
        if (job->referencePhase) return referenceTile(view);
        return gpu ? gpu->render(*job->scene, view, s) : render::renderCpu(*job->scene, view, s);
    }

    // A tile's kept pixels of cube face `face` into cubeFaces: the ray-caster's straight from the
    // GPU, the path tracer's (made on the CPU) uploaded.
    void renderTileIntoCube(const render::View& view, int face, const image::PixelRect& keep,
                            const render::MarchSettings& s) {
        if (job->referencePhase) {
            render::writeImageRect(cubeFaces.id(), face, referenceTile(view), keep);
            return;
        }
        gpu->renderIntoCubeFace(*job->scene, view, s, cubeFaces.id(), face, keep);
    }

    // The cube texture for the job's faces: made at their size, and cleared where the kept
    // rectangles changed (a new FOV or face size), so that what a frame does not render is zero
    // as in the CPU's faces.
    void prepareCubeFaces(const Job& j) {
        const int size = j.views[0].width;
        if (!cubeFaces.id() || cubeFaceSize != size) {
            cubeFaces = fisheye::makeCubeTexture(size);
            cubeFaceSize = size;
        } else if (cubeKeep != j.keep) {
            glClearTexImage(cubeFaces.id(), 0, GL_RGBA, GL_FLOAT, nullptr);
        }
        cubeKeep = j.keep;
    }

    // quality: reference (docs/rendering-shows.md "The reference quality"): the Monte-Carlo
    // path tracer, every order of scattering, on the CPU, down to the frame's noise target; its
    // progress on stderr, its noise kept for the frame's stamps.
    image::Image referenceTile(const render::View& view) {
        Job& j = *job;
        const accuracy::ReferenceSettings rs;
        const accuracy::ProgressiveReference r = accuracy::renderReferenceToNoise(
            *j.scene, *j.referencePhase, view, rs, j.referenceTarget, [&](int samples, double noise) {
                std::fprintf(stderr, "dustdome: reference: tile %zu of %zu, %d paths per pixel, noise %.2f%% (target %.2f%%)\n",
                             j.next + 1, j.tiles.size(), samples, 100 * noise, 100 * j.referenceTarget.relative);
            });
        ReferenceResult& out = *j.reference;
        out.noise = std::max(out.noise, r.noise);
        out.minSamples = out.minSamples == 0 ? r.samplesPerPixel : std::min(out.minSamples, r.samplesPerPixel);
        out.maxSamples = std::max(out.maxSamples, r.samplesPerPixel);
        out.met = out.met && r.met;
        return r.image.radiance;
    }
    std::optional<ReferenceResult> lastReference;

    // The views of the frame and the pixels of each that it uses.
    void planViews(Job& j, const scene::SceneState& state, const FrameRequest& request) {
        const render::RenderCamera camera = render::renderCamera(state.camera);
        const int level = request.coarseLevel;
        if (j.view == FrameView::Perspective) {
            const int w = std::max(1, request.width >> level), h = std::max(1, request.height >> level);
            j.views.push_back(render::perspectiveView(camera, state.camera.perspectiveFovDeg, w, h));
            j.keep.push_back(j.views.back().region);
            return;
        }
        j.spec = domeSpec(state, request);
        const int fullFace = options.faceSize > 0 ? options.faceSize : fisheye::fullResolutionFaceSize(j.spec);
        const int face = std::max(16, fullFace >> level);
        if (j.direct) {
            // The domemaster at the size that the face size asks for (the quality ladder).
            fisheye::DomemasterSpec spec = j.spec;
            const double scale = double(face) / double(fisheye::fullResolutionFaceSize(j.spec));
            spec.size = std::max(16, std::min(j.spec.size, int(std::lround(j.spec.size * scale))));
            spec.rimFeather = j.spec.rimFeather * double(spec.size) / double(j.spec.size);
            j.spec = spec;
            j.views.push_back(fisheye::domemasterView(camera, spec));
            j.keep.push_back(j.views.back().region);
            return;
        }
        // The cube in dome space: cube = domeFromCamera · camera (fisheye/domemaster.h), each
        // face limited to what the dome samples (all of every face for a cube image).
        const glm::dmat3 cubeToCamera = glm::transpose(fisheye::domeFromCamera(j.spec));
        const auto needed = fisheye::neededFaceRects(j.spec.fovDegrees, face);
        for (image::CubeFace f : image::k_cubeFaces) {
            j.views.push_back(render::cubeFaceView(camera, cubeToCamera, f, face));
            j.keep.push_back(j.view == FrameView::Cube ? j.views.back().region : needed[std::size_t(f)]);
        }
    }

    // Whether the stars are drawn on the views that are ray-cast (a perspective image, the cube
    // faces of a cube image, a domemaster ray-cast directly) or, for a domemaster made from cube
    // faces, on the domemaster after resampling (addDomeStars): the point-spread function is one
    // of angle on the final image, so a star on a cube face's edge or corner keeps all its flux.
    static bool starsOnViews(const Job& j) { return j.view != FrameView::Dome || j.direct; }

    // The catalog stars of the show's sky, as directions and fluxes in the world (sky/sky.h).
    std::vector<render::DistantStar> skyStars(const scene::Sky& s, double cameraExposureStops) {
        if (s.catalog == scene::SkyCatalog::None) return {};
        const sky::StarCatalog* catalog = &sky::StarCatalog::builtin();
        if (s.catalog == scene::SkyCatalog::File) {
            if (!skyFromFile || skyFile != s.file) {
                skyFromFile = sky::StarCatalog::read(s.file);
                skyFile = s.file;
            }
            catalog = &*skyFromFile;
        }
        constexpr double k_rad = std::numbers::pi / 180.0;
        std::vector<render::DistantStar> out;
        // At the sky's own exposure, whatever the camera's (docs/sky.md "Exposure").
        const double gain = render::skyFluxGain(sky::fluxFromMagnitude(0.0), s.exposureStops, cameraExposureStops);
        for (const sky::SkyPoint& p : sky::skyPoints(*catalog, s.magnitudeLimit, gain, s.raDeg * k_rad, s.decDeg * k_rad))
            out.push_back({p.direction, p.flux});
        return out;
    }

    // The show's stars and the sky's on one view (the stars' images, star_image.h and sky_image.h),
    // handed to `add` a batch at a time in a fixed order: the show's, then the sky's in chunks.
    static void viewStars(const Job& j, const render::View& view,
                          const std::function<void(std::span<const render::StarImage>)>& add) {
        add(render::starImages(*j.scene, view, j.settings, j.glareCeiling));
        if (!j.sky.empty()) render::distantStarImages(*j.scene, j.sky, view, j.settings, j.skyMinRadiance, add);
    }

    // The same stars as points in the same order (star_image.h, sky_image.h), for the GPU's
    // drawing (render::GpuPointImages).
    static std::vector<render::PointSource> viewPoints(const Job& j, const render::View& view) {
        std::vector<render::PointSource> points = render::starPoints(*j.scene, view, j.settings, j.glareCeiling);
        if (!j.sky.empty()) {
            const std::vector<render::PointSource> sky =
                render::distantStarPoints(*j.scene, j.sky, view, j.settings, j.skyMinRadiance);
            points.insert(points.end(), sky.begin(), sky.end());
        }
        return points;
    }

    // Adds the stars to a ray-cast view's image (a perspective image, a cube image's face, a
    // domemaster ray-cast directly) over view.region: on the GPU (render::GpuPointImages) into
    // the region's rows, uploaded and read back, or, with cpuStars or without a GL context, on
    // the CPU (render::addStarImages), the reference.
    void addViewStars(const Job& j, const render::View& view, image::Image& img) {
        if (!gpuStars) {
            viewStars(j, view, [&](std::span<const render::StarImage> stars) { render::addStarImages(stars, img); });
            return;
        }
        const std::vector<render::PointSource> points = viewPoints(j, view);
        const int y0 = std::max(0, view.region.y0), y1 = std::min(img.height, view.region.y1);
        if (points.empty() || y0 >= y1) return;
        const std::size_t rowFloats = std::size_t(img.width) * img.channelCount();
        const std::size_t bytes = std::size_t(y1 - y0) * rowFloats * sizeof(float);
        float* rows = img.pixels.data() + std::size_t(y0) * rowFloats;
        if (bytes > viewPixelBytes) {
            viewPixels = gl::Buffer::ofSize(bytes, GL_DYNAMIC_COPY);
            viewPixelBytes = bytes;
        }
        glNamedBufferSubData(viewPixels.id(), 0, GLsizeiptr(bytes), rows);
        gpuStars->add(view, points, viewPixels, false, {int(img.channelCount()), y0});
        glMemoryBarrier(GL_BUFFER_UPDATE_BARRIER_BIT);
        glGetNamedBufferSubData(viewPixels.id(), 0, GLsizeiptr(bytes), rows);
        if (const GLenum e = glGetError(); e != GL_NO_ERROR)
            throw Error(gl::errorMessage(e) + " while drawing a view's stars on the GPU");
    }

    // Adds the stars' images to the resampled domemaster, premultiplied by the rim's alpha as the
    // resampler's colour is: on the GPU into the resampler's buffer (`pixels`) by
    // render::GpuPointImages, the frame staying there; on the CPU (render/star_image.h) into
    // `frame`, or, with cpuStars, into the GPU's buffer (the rows the stars span read back, the
    // window grown as batches need it, and written back once).
    void addDomeStars(const Job& j) {
        const render::View dome = fisheye::domemasterView(j.views[0].camera, j.spec);
        const int n = j.spec.size;
        if (frameOnGpu && gpuStars) {
            gpuStars->add(dome, viewPoints(j, dome), pixels, true);
            return;
        }
        if (frameOnGpu) glMemoryBarrier(GL_BUFFER_UPDATE_BARRIER_BIT);
        const std::size_t rowFloats = std::size_t(n) * 4;
        auto rowBytes = [&](int rows) { return GLsizeiptr(std::size_t(rows) * rowFloats * sizeof(float)); };
        auto rowOffset = [&](int y) { return GLintptr(std::size_t(y) * rowFloats * sizeof(float)); };
        // The rows [w0, w1) of the GPU frame, at window[(y - w0) * rowFloats].
        std::vector<float> window;
        int w0 = 0, w1 = 0;
        viewStars(j, dome, [&](std::span<const render::StarImage> stars) {
            int y0 = n, y1 = 0;
            for (const render::StarImage& s : stars)
                if (!s.rect.empty()) y0 = std::min(y0, s.rect.y0), y1 = std::max(y1, s.rect.y1);
            if (y0 >= y1) return;
            if (frameOnGpu && (w0 >= w1 || y0 < w0 || y1 > w1)) {
                // Grow the window to [min(y0, w0), max(y1, w1)), reading only the rows it lacks.
                const int n0 = w0 < w1 ? std::min(y0, w0) : y0, n1 = w0 < w1 ? std::max(y1, w1) : y1;
                std::vector<float> grown(std::size_t(n1 - n0) * rowFloats);
                if (w0 < w1) std::copy(window.begin(), window.end(), grown.begin() + std::ptrdiff_t(std::size_t(w0 - n0) * rowFloats));
                auto read = [&](int a, int b) {
                    if (a < b) glGetNamedBufferSubData(pixels.id(), rowOffset(a), rowBytes(b - a), &grown[std::size_t(a - n0) * rowFloats]);
                };
                if (w0 < w1) {
                    read(n0, w0);
                    read(w1, n1);
                } else {
                    read(n0, n1);
                }
                window = std::move(grown);
                w0 = n0, w1 = n1;
            }
            render::forEachStarRow(stars, [&](const render::StarImage& s, int y) {
                for (int x = s.rect.x0; x < s.rect.x1; ++x) {
                    const float a = float(fisheye::rimAlpha(j.spec, {x + 0.5, y + 0.5}));
                    for (int c = 0; c < 3; ++c) {
                        float& v = frameOnGpu ? window[std::size_t(y - w0) * rowFloats + std::size_t(x) * 4 + std::size_t(c)]
                                              : frame.at(x, y, std::size_t(c));
                        v += a * s.at(x, y, c);
                    }
                }
            });
        });
        if (frameOnGpu && w0 < w1) glNamedBufferSubData(pixels.id(), rowOffset(w0), rowBytes(w1 - w0), window.data());
    }

    void finish(Job& j) {
        const auto t0 = Clock::now();
        frameOnGpu = false;
        textureCurrent = false;
        if (j.view == FrameView::Dome && !j.direct) {
            const fisheye::ResampleOptions ro{.supersample = options.supersample};
            if (j.facesOnGpu) {
                // The faces are in cubeFaces already; the domemaster stays on the GPU too, in
                // `pixels`, with the stars drawn there (addDomeStars), until lastFrame() reads it
                // back once.
                const std::size_t bytes = std::size_t(j.spec.size) * std::size_t(j.spec.size) * 4 * sizeof(float);
                if (bytes != pixelBytes) {
                    pixels = gl::Buffer::ofSize(bytes, GL_DYNAMIC_COPY);
                    pixelBytes = bytes;
                }
                glMemoryBarrier(GL_TEXTURE_FETCH_BARRIER_BIT | GL_TEXTURE_UPDATE_BARRIER_BIT);
                resampler->dispatch(cubeFaces.id(), j.spec, ro, pixels);
                frameOnGpu = true;
            } else {
                image::CubeMap cube;
                cube.size = j.images[0].width;
                for (std::size_t f = 0; f < 6; ++f) cube.faces[f] = std::move(j.images[f]);
                frame = fisheye::resampleToDomemaster(cube, j.spec, ro);
            }
            frameWidth = frameHeight = j.spec.size;
            if (j.settings.drawStars) addDomeStars(j);
        } else if (j.view == FrameView::Dome) {
            // As the resampler's output: premultiplied RGBA, alpha the circle's coverage of the
            // pixel (fisheye::rimAlpha); the ray through the pixel centre gives the colour.
            const image::Image& img = j.images[0];
            const int n = j.spec.size;
            frame = image::Image(n, n, {"R", "G", "B", "A"});
            for (int y = 0; y < n; ++y)
                for (int x = 0; x < n; ++x) {
                    const float a = float(fisheye::rimAlpha(j.spec, {x + 0.5, y + 0.5}));
                    for (std::size_t c = 0; c < 3; ++c) frame.at(x, y, c) = a * img.at(x, y, c);
                    frame.at(x, y, 3) = a;
                }
            frameWidth = frameHeight = n;
        } else {
            // Perspective, or the six faces side by side in CubeFace (GL) order; alpha 1.
            const int w = j.images[0].width, h = j.images[0].height;
            const int count = int(j.images.size());
            frame = image::Image(count * w, h, {"R", "G", "B", "A"});
            for (int v = 0; v < count; ++v)
                for (int y = 0; y < h; ++y)
                    for (int x = 0; x < w; ++x) {
                        for (std::size_t c = 0; c < 3; ++c)
                            frame.at(v * w + x, y, c) = j.images[std::size_t(v)].at(x, y, c);
                        frame.at(v * w + x, y, 3) = 1.0f;
                    }
            frameWidth = count * w;
            frameHeight = h;
        }
        if (gpu) {
            if (const GLenum e = glGetError(); e != GL_NO_ERROR)
                throw Error(gl::errorMessage(e) + " while finishing a frame");
        }
        j.timings.resampling = since(t0);
        settings = j.settings;
        timings = j.timings;
        lastReference = j.reference;
    }
};

FrameRenderer::FrameRenderer(const FrameRendererOptions& options)
    : m_impl(std::make_unique<Impl>(options)) {}
FrameRenderer::~FrameRenderer() = default;

scene::QualityPreset FrameRenderer::quality(const scene::SceneState& s) const {
    return m_impl->quality(s);
}
int FrameRenderer::domeSize(const scene::SceneState& s) const {
    return m_impl->options.size.value_or(s.dome.size);
}
bool FrameRenderer::usesGpu() const { return m_impl->gpu != nullptr; }
const std::string& FrameRenderer::rendererName() const { return m_impl->rendererName; }
const color::ColorConfig& FrameRenderer::colorConfig() const { return m_impl->config; }
const render::PrepareStats& FrameRenderer::prepareStats() const { return m_impl->preparer.stats(); }
std::optional<render::GpuRenderStats> FrameRenderer::gpuStats() const {
    if (!m_impl->gpu) return std::nullopt;
    return m_impl->gpu->stats();
}
const render::MarchSettings& FrameRenderer::marchSettings() const { return m_impl->settings; }
int FrameRenderer::width() const { return m_impl->frameWidth; }
int FrameRenderer::height() const { return m_impl->frameHeight; }

void FrameRenderer::setShaderSourceRoot(const std::filesystem::path& root) {
    m_impl->makeCurrent();
    if (m_impl->gpu) m_impl->gpu->setShaderSourceRoot(root);
    if (m_impl->resampler) m_impl->resampler->setShaderSourceRoot(root);
}

void FrameRenderer::begin(const scene::SceneState& state, const FrameRequest& request) {
    Impl& m = *m_impl;
    m.makeCurrent();
    m.job.reset();
    if (request.coarseLevel < 0 || request.coarseLevel > 8)
        throw Error("coarse level must be in [0, 8] (got " + std::to_string(request.coarseLevel) + ")");
    auto job = std::make_unique<Impl::Job>();
    const auto t0 = Clock::now();
    job->sceneStorage = m.preparer.prepare(state, request.quality.value_or(m.quality(state)));
    if (!request.drawBackground) job->sceneStorage.background = nullptr;
    job->scene = &job->sceneStorage;
    job->timings.prepare = since(t0);
    job->view = request.view;
    job->onTile = request.onTile;
    job->direct = request.view == FrameView::Dome && m.options.domePath == DomePath::Direct;

    // The one decision of the march settings (render/auto_quality.h); the coarse level and an
    // explicit multires choice on top.
    const scene::QualityPreset preset = request.quality.value_or(m.quality(state));
    render::MarchSettings s = render::frameMarchSettings(preset, *job->scene, state.camera.position);
    if (preset == scene::QualityPreset::Reference) {
        // The path tracer takes every order of scattering itself: no multires levels.
        s.multiresLevels = 0;
        job->referencePhase = std::make_unique<optics::HenyeyGreenstein>(state.nebula.optics.g);
        job->referenceTarget.relative = state.referenceNoisePercent / 100.0;
        job->reference = ReferenceResult{.target = job->referenceTarget.relative, .met = true};
    }
    // An explicit multires choice (the preview's key) for the paper's hierarchy only: the path
    // tracer and the object-space source take every order of scattering themselves, and levels
    // on top would add that light a second time.
    if (request.multiresLevels && !job->referencePhase && !job->scene->multipleScattering)
        s.multiresLevels = *request.multiresLevels;
    s.stepVoxels *= double(1 << request.coarseLevel);
    s.drawStars = request.drawStars;
    s.exactSource = m.options.exactSource || state.exactSource;
    s.jitter = m.options.jitter;
    job->settings = s;

    m.planViews(*job, state, request);
    if (request.drawStars) {
        const double exposure = scene::appliedExposure(state.camera);
        job->sky = m.skyStars(state.sky, exposure);
        job->skyMinRadiance = render::skyMinRadiance(std::exp2(exposure));
        job->glareCeiling = m.glareLevel(state) / std::exp2(exposure);
    }
    // A domemaster's faces go straight into the GPU's cube texture when the resampler is there;
    // every other view is assembled on the CPU.
    job->facesOnGpu = request.view == FrameView::Dome && !job->direct && m.resampler;
    if (job->facesOnGpu)
        m.prepareCubeFaces(*job);
    else
        for (const render::View& v : job->views)
            job->images.emplace_back(v.width, v.height, std::vector<std::string>{"R", "G", "B"});
    job->tiles = planTiles(job->views, job->keep, s.multiresLevels, request.tileSize);
    job->tilesLeft.assign(job->views.size(), 0);
    for (const Tile& t : job->tiles) ++job->tilesLeft[std::size_t(t.view)];
    m.job = std::move(job);
}

bool FrameRenderer::refine(double budgetSeconds) {
    Impl& m = *m_impl;
    DD_CHECK(m.job);
    Impl::Job& job = *m.job;
    m.makeCurrent();
    const auto start = Clock::now();
    try {
        if (job.next == job.tiles.size()) {
            // All tiles done: the frame, in a call of its own, so that one call costs about the
            // budget or the finish (upload and resample), not both.
            m.finish(job);
            m.job.reset();
            return true;
        }
        render::MarchSettings tileSettings = job.settings;
        tileSettings.drawStars = false;
        do {
            const Tile& t = job.tiles[job.next];
            render::View view = job.views[std::size_t(t.view)];
            view.region = t.rendered;
            if (job.facesOnGpu) {
                // No stars on these views (starsOnViews): they are drawn on the domemaster.
                m.renderTileIntoCube(view, t.view, t.keep, tileSettings);
                ++job.next;
                if (job.onTile) job.onTile(int(job.next), int(job.tiles.size()));
                continue;
            }
            const image::Image part = m.renderTile(view, tileSettings);
            image::Image& out = job.images[std::size_t(t.view)];
            for (int y = t.keep.y0; y < t.keep.y1; ++y)
                for (int x = t.keep.x0; x < t.keep.x1; ++x)
                    for (std::size_t c = 0; c < 3; ++c) out.at(x, y, c) = part.at(x, y, c);
            // A star's footprint spans tiles, and finding its transmittance is a CPU march: the
            // stars are added once the view's last tile is in, over the pixels the frame uses,
            // after the march (as GpuRenderer::render and renderCpu do within one call); on a
            // domemaster made from cube faces, after resampling (Impl::addDomeStars).
            if (--job.tilesLeft[std::size_t(t.view)] == 0 && job.settings.drawStars && Impl::starsOnViews(job)) {
                render::View whole = job.views[std::size_t(t.view)];
                whole.region = job.keep[std::size_t(t.view)];
                m.addViewStars(job, whole, out);
            }
            ++job.next;
            if (job.onTile) job.onTile(int(job.next), int(job.tiles.size()));
        } while (job.next < job.tiles.size() && since(start) < budgetSeconds);
    } catch (...) {
        m.job.reset();
        throw;
    }
    job.timings.rayCasting += since(start);
    return false;
}

void FrameRenderer::abandon() { m_impl->job.reset(); }
bool FrameRenderer::refining() const { return m_impl->job != nullptr; }
int FrameRenderer::tilesDone() const { return m_impl->job ? int(m_impl->job->next) : 0; }
int FrameRenderer::tileCount() const { return m_impl->job ? int(m_impl->job->tiles.size()) : 0; }

image::Image FrameRenderer::render(const scene::SceneState& state, const FrameRequest& request,
                                   FrameTimings* timings) {
    renderInPlace(state, request, timings);
    // The frame's one read-back from the GPU (or its copy on the CPU) counts with its assembly.
    const auto t0 = Clock::now();
    image::Image frame = lastFrame();
    if (timings) timings->resampling += since(t0);
    return frame;
}

void FrameRenderer::renderInPlace(const scene::SceneState& state, const FrameRequest& request,
                                  FrameTimings* timings) {
    FrameRequest whole = request;
    whole.tileSize = 0;  // one tile per view
    begin(state, whole);
    while (!refine(std::numeric_limits<double>::infinity())) {
    }
    if (timings) {
        timings->prepare = m_impl->timings.prepare;
        timings->rayCasting = m_impl->timings.rayCasting;
        timings->resampling = m_impl->timings.resampling;
    }
}

std::optional<ReferenceResult> FrameRenderer::lastReference() const { return m_impl->lastReference; }

image::Image FrameRenderer::lastFrame() const {
    const Impl& m = *m_impl;
    if (!m.frameOnGpu) return m.frame;
    m.makeCurrent();
    image::Image img(m.frameWidth, m.frameHeight, {"R", "G", "B", "A"});
    glGetNamedBufferSubData(m.pixels.id(), 0, GLsizeiptr(img.pixels.size() * sizeof(float)), img.pixels.data());
    if (const GLenum e = glGetError(); e != GL_NO_ERROR)
        throw Error(gl::errorMessage(e) + " while reading a frame back");
    return img;
}

GLuint FrameRenderer::texture() {
    Impl& m = *m_impl;
    if (!m.gpu || m.frameWidth == 0) return 0;
    if (m.textureCurrent) return m.texture.id();
    m.makeCurrent();
    if (!m.texture.id() || m.textureWidth != m.frameWidth || m.textureHeight != m.frameHeight) {
        GLuint id = 0;
        glCreateTextures(GL_TEXTURE_2D, 1, &id);
        glTextureStorage2D(id, 1, GL_RGBA32F, m.frameWidth, m.frameHeight);
        glTextureParameteri(id, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
        glTextureParameteri(id, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
        glTextureParameteri(id, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
        glTextureParameteri(id, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
        m.texture = gl::Texture(id);
        m.textureWidth = m.frameWidth;
        m.textureHeight = m.frameHeight;
    }
    glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
    if (m.frameOnGpu) {
        // The resampler's buffer becomes the texture through a pixel-unpack copy, without leaving
        // the GPU.
        glMemoryBarrier(GL_PIXEL_BUFFER_BARRIER_BIT | GL_TEXTURE_UPDATE_BARRIER_BIT);
        glBindBuffer(GL_PIXEL_UNPACK_BUFFER, m.pixels.id());
        glTextureSubImage2D(m.texture.id(), 0, 0, 0, m.frameWidth, m.frameHeight, GL_RGBA, GL_FLOAT, nullptr);
        glBindBuffer(GL_PIXEL_UNPACK_BUFFER, 0);
    } else {
        glTextureSubImage2D(m.texture.id(), 0, 0, 0, m.frameWidth, m.frameHeight, GL_RGBA, GL_FLOAT,
                            m.frame.pixels.data());
    }
    m.textureCurrent = true;
    return m.texture.id();
}

fisheye::AudienceZones audienceZones(const scene::SceneState& state) {
    fisheye::AudienceZones z;
    z.theatreTilt = state.guides.theatreTiltDeg;
    z.sweetSpotElevation = state.guides.sweetSpotElevationDeg;
    z.sweetSpotRadius = state.guides.sweetSpotRadiusDeg;
    z.safeActionRadius = state.guides.safeActionRadiusDeg;
    z.safeActionFloor = state.guides.safeActionFloorDeg;
    return z;
}

fisheye::DomemasterSpec guideSpec(const scene::SceneState& state, int size) {
    return {size, state.dome.fovDeg, state.dome.tiltDeg};
}

color::SceneLinearOptions deliveryColorOptions(const scene::SceneState& state) {
    color::SceneLinearOptions o;
    o.space = state.output.exrColorspace;
    o.exposureStops = scene::appliedExposure(state.camera);
    return o;
}

color::DisplayOptions previewColorOptions(const scene::SceneState& state) {
    color::DisplayOptions o;
    o.display = state.output.ocioDisplay;
    o.view = state.output.ocioView;
    o.exposureStops = scene::appliedExposure(state.camera);
    return o;
}

std::vector<std::pair<std::string, std::string>> colorSettingErrors(const scene::SceneState& state,
                                                                    const color::ColorConfig& config) {
    std::vector<std::pair<std::string, std::string>> errors;
    try {
        (void)color::SceneLinearTransform(config, deliveryColorOptions(state));
    } catch (const Error& e) {
        errors.emplace_back("output.exr_colorspace", e.what());
    }
    try {
        (void)color::DisplayTransform(config, previewColorOptions(state));
    } catch (const Error& e) {
        // The transform's message; the key is the display's when the config lacks it, else the
        // view's (DisplayTransform checks the display first).
        const std::vector<std::string> displays = config.displays();
        const std::string& display = state.output.ocioDisplay;
        const bool badDisplay =
            !display.empty() && std::find(displays.begin(), displays.end(), display) == displays.end();
        errors.emplace_back(badDisplay ? "output.ocio_display" : "output.ocio_view", e.what());
    }
    return errors;
}

void checkColorSettings(const timeline::Show& show, const color::ColorConfig& config) {
    std::vector<InputError> errors;
    for (const auto& [key, message] : colorSettingErrors(show.evaluateFrame(show.firstFrame()), config))
        errors.emplace_back(show.where(key), "'" + key + "': " + message);
    if (!errors.empty()) throw timeline::ShowError(std::move(errors));
}

std::vector<std::pair<std::string, std::string>> showFileErrors(const scene::SceneState& state) {
    std::vector<std::pair<std::string, std::string>> errors;
    auto probe = [&](const char* key, auto&& open) {
        try {
            open();
        } catch (const Error& e) {
            errors.emplace_back(key, e.what());
        }
    };
    // Volumes: their header or sidecar, as render's memory plan reads them (probeVolume); an
    // emission file must hold an emission grid (the preparer's check).
    if (state.nebula.dust.kind == scene::VolumeSourceKind::File)
        probe("nebula.dust.file", [&] { (void)volumes::probeVolume(state.nebula.dust.file); });
    if (state.nebula.emission.kind == scene::VolumeSourceKind::File)
        probe("nebula.emission.file", [&] {
            const auto shape = volumes::probeVolume(state.nebula.emission.file);
            if (shape && !shape->emission)
                throw Error("emission file '" + state.nebula.emission.file + "' has no emission grid");
        });
    // The background and the catalog: read as the frame pipeline reads them.
    if (!state.background.file.empty())
        probe("background.file", [&] { (void)render::loadBackground(state.background); });
    if (state.sky.catalog == scene::SkyCatalog::File)
        probe("sky.file", [&] { (void)sky::StarCatalog::read(state.sky.file); });
    return errors;
}

void checkShowFiles(const timeline::Show& show) {
    std::vector<InputError> errors;
    for (const auto& [key, message] : showFileErrors(show.evaluateFrame(show.firstFrame())))
        errors.emplace_back(show.where(key), "'" + key + "': " + message);
    if (!errors.empty()) throw timeline::ShowError(std::move(errors));
}

image::Image FrameRenderer::preview(const scene::SceneState& state, const image::Image& frame) const {
    image::Image p = frame;
    color::DisplayTransform(m_impl->config, previewColorOptions(state)).apply(p);
    return p;
}

void FrameRenderer::deliver(const scene::SceneState& state, const image::Image& frame,
                            const FrameFiles& files, FrameTimings* timings,
                            image::Image* previewOut, FrameView view) {
    Impl& m = *m_impl;
    double colorTime = 0, writeTime = 0;

    std::map<std::string, std::string> stamps = files.extraStamps;
    stamps[k_stampShow] = state.show.name;
    stamps[k_stampParameters] =
        stampedParameters(state, view == FrameView::Dome ? frame.width : state.dome.size, quality(state));
    stamps[k_stampVersion] = std::string(versionString());
    stamps[k_stampShowHash] = hex16(state.show.sourceHash);
    stamps[k_stampStateHash] = hex16(frameStateHash(stamps[k_stampParameters]));
    stamps[k_stampQuality] = std::string(scene::toString(quality(state)));
    stamps[k_stampRenderer] = m.rendererName;
    stamps[k_stampView] = std::string(toString(view));
    {
        char stops[32];
        std::snprintf(stops, sizeof stops, "%.4f", scene::appliedExposure(state.camera));
        stamps[k_stampExposure] = stops;
    }
    if (m.lastReference) {
        // The path tracer's own noise (accuracy::relativeNoise), the worst view's, and its paths.
        char noise[32];
        std::snprintf(noise, sizeof noise, "%.5f", m.lastReference->noise);
        stamps["dustdome:referenceNoise"] = noise;
        stamps["dustdome:referenceSamples"] = m.lastReference->minSamples == m.lastReference->maxSamples
            ? std::to_string(m.lastReference->minSamples)
            : std::to_string(m.lastReference->minSamples) + "-" + std::to_string(m.lastReference->maxSamples);
    }
    if (view == FrameView::Cube)
        stamps["dustdome:cubeFaces"] =
            "+x -x +y -y +z -z, left to right, in dome space: x right, y the dome's zenith, -z its "
            "front (the camera's frame turned by dome.tilt about x, fisheye/domemaster.h); each face "
            "as an OpenGL cube map face (GL 4.5 core, Table 8.19), its top row first";

    // The display-referred preview: the show's display and view, exposure before the view,
    // opaque over black (image::flattenOverBlack: viewers showed the transparent corners white,
    // issue 22); 8-bit files are dithered as they are quantized (image::PngWriteOptions::dither).
    // The files hold the same pixels and the same stamps (PNG tEXt chunks; TIFF and JPEG one
    // JSON object, stampsAsText), each written atomically. Integer samples are finite by
    // construction (the writers clamp to [0, 1], NaN to 0).
    if (!files.png.empty() || !files.tiff.empty() || !files.jpeg.empty() || previewOut) {
        auto t0 = Clock::now();
        image::Image opaque = frame;
        image::flattenOverBlack(opaque);
        image::Image p = preview(state, opaque);
        image::blackOutsideCoverage(p, frame);
        std::map<std::string, std::string> text = stamps;
        // Review files only (issue 20 item 8): the guides go on the 8-bit PNG, the JPEG and the
        // preview handed back (the contact sheet's and the movie's frames), never on a TIFF or
        // a 16-bit PNG (deliveries) and never on the EXR.
        const int pngBits = files.pngBits.value_or(state.output.pngBits);
        std::optional<image::Image> guided;
        std::map<std::string, std::string> guidedText = text;
        if (files.guides && view == FrameView::Dome) {
            guided = p;
            const fisheye::DomemasterSpec spec = guideSpec(state, frame.width);
            fisheye::drawDomeGuides(*guided, spec, audienceZones(state));
            guidedText[k_stampGuides] = fisheye::describeDomeGuides(spec, audienceZones(state));
        }
        colorTime += since(t0);
        t0 = Clock::now();
        for (auto* t : {&text, &guidedText}) {
            (*t)[k_stampFrame] = std::to_string(state.time.frame);
            char time[64];
            std::snprintf(time, sizeof time, "%.9g", state.time.seconds);
            (*t)[k_stampTime] = time;
        }
        const bool pngGuided = guided && pngBits == 8;
        if (!files.png.empty()) {
            image::PngWriteOptions po;
            po.bitDepth = pngBits;
            po.text = pngGuided ? guidedText : text;
            image::writePng(files.png, pngGuided ? *guided : p, po);
        }
        if (!files.tiff.empty()) {
            image::TiffWriteOptions to;
            to.bitDepth = files.tiffBits.value_or(state.output.tiffBits);
            to.description = stampsAsText(text);
            image::writeTiff(files.tiff, p, to);
        }
        if (!files.jpeg.empty()) {
            image::JpegWriteOptions jo;
            jo.quality = files.jpegQuality.value_or(state.output.jpegQuality);
            jo.comment = stampsAsText(guided ? guidedText : text);
            image::writeJpeg(files.jpeg, guided ? *guided : p, jo);
        }
        writeTime += since(t0);
        if (guided) p = std::move(*guided);
        if (previewOut) *previewOut = std::move(p);
    }

    // Delivery: scene-linear in the show's EXR space (ACES2065-1 by default), exposure applied.
    if (!files.exr.empty()) {
        auto t0 = Clock::now();
        image::Image img = frame;
        const color::SceneLinearTransform toDelivery(m.config, deliveryColorOptions(state));
        toDelivery.apply(img);
        colorTime += since(t0);

        t0 = Clock::now();
        image::ExrWriteOptions exr;
        exr.pixelType = files.exrPixelType;
        exr.attributes.strings = stamps;
        exr.attributes.strings[k_stampColorspace] = toDelivery.space();
        exr.attributes.ints[k_stampFrame] = int(state.time.frame);
        exr.attributes.floats[k_stampTime] = float(state.time.seconds);
        exr.attributes.chromaticities = toDelivery.chromaticities();
        exr.clampedCountAttribute = k_stampClampedToHalf;
        const std::size_t clamped = image::writeExr(files.exr, img, exr);
        if (timings) timings->clampedToHalf = clamped;
        writeTime += since(t0);
    }
    if (timings) {
        timings->color = colorTime;
        timings->writing = writeTime;
    }
}

FrameTimings FrameRenderer::renderFrame(const scene::SceneState& state, const FrameFiles& files,
                                        image::Image* previewOut, const FrameRequest& request) {
    FrameTimings t;
    const image::Image frame = render(state, request, &t);
    deliver(state, frame, files, &t, previewOut, request.view);
    return t;
}

image::Image domeSimulation(FrameRenderer& renderer, const scene::SceneState& state,
                            const fisheye::DomeSeat& seat, bool guides) {
    fisheye::DomeSeat theatreSeat = seat;
    theatreSeat.theatreTiltDeg = state.guides.theatreTiltDeg;  // the show's theatre
    theatreSeat.validate();
    const image::Image frame = renderer.render(state, {});
    FrameFiles none;
    none.guides = guides;
    image::Image preview;
    renderer.deliver(state, frame, none, nullptr, &preview, FrameView::Dome);
    return fisheye::domeInteriorView(preview, guideSpec(state, frame.width), theatreSeat);
}

}  // namespace dustdome::sequence
