#pragma once
// The stars' point images drawn on the GPU (issue 23 item 5, issue 19 item 5; docs/rendering.md
// "Stars"): the twin of pointImage (star_image.h), the reference, for a frame that stays on the
// GPU. Each point's setup (PointSetup: where it lands, its radii, its footprint) is worked out on
// the CPU, cheaply; the GPU evaluates the point-spread function (shaders/render/star_psf.glsl,
// the same file the CPU compiles in double) once at every pixel of every footprint, keeping the
// shapes, and sums them for the discrete normalization of each part (per footprint row, then per
// point in row order, and the glare ceiling's lost flux the same way); then it adds the images
// to the frame a row of a point per invocation, in layers of points whose pixels do not meet,
// one layer after the other, so that each pixel adds its points in their order. The result is deterministic and agrees with the CPU's to float rounding
// (fisheye/tests/gpu_point_images_test.cpp).
//
// Every view: with a ray generator (a domemaster, fisheye::domemasterView) the pixels' directions
// come from its GLSL (RayGenerator::shaderName), which must define, besides generateRay,
// generateRayPastEdge, raySolidAngleDensity, rayAtPixel and rayCoverage
// (fisheye/shaders/fisheye/domemaster_rays.glsl); a linear view's (a perspective image, a cube
// face) from render/rays.glsl and render/linear_point_rays.glsl, with the view's rayBasis.
#include "dustdome/gl/buffer.h"
#include "dustdome/gl/shader.h"
#include "dustdome/render/star_image.h"

#include <map>
#include <memory>
#include <span>
#include <string>

namespace dustdome::render {

// What the last add() did, for the bench.
struct GpuPointImageStats {
    std::size_t points = 0;       // points drawn (those with a written pixel)
    std::size_t rows = 0;         // footprint rows summed
    std::size_t layers = 0;       // the drawing's layers (dispatches of point_images.comp's DRAW)
    std::size_t drawRows = 0;     // written rows drawn (DRAW's tasks)
    std::size_t pixels = 0;       // the footprints' boxes' pixels (ROW_SUMS' shapes)
    double setupSeconds = 0.0;    // the CPU's part: setups, row tasks, layers, uploads
    // With GpuPointImages::setProfiling: the CPU's part split (each point's pointSetup; the row
    // tasks and layers; the uploads), and each pass's wall time from a glFinish before and
    // after it (ROW_SUMS, WEIGHTS, ROW_LOST, LOST, DRAW); 0 otherwise.
    double pointSetupSeconds = 0.0, binSeconds = 0.0, uploadSeconds = 0.0;
    double passSeconds[5] = {};
};

// The frame the points are added to: a buffer of float pixels, row-major, top row first,
// `channels` per pixel (4: RGBA, the resampler's buffer; 3: RGB, a ray-cast view's image), which
// holds the view's rows from firstRow on (those the points' written pixels lie in: the view's
// region's).
struct PointFrame {
    int channels = 4;
    int firstRow = 0;
};

class GpuPointImages {
public:
    // Needs a current GL 4.5 context; compiles on the first add() per ray generator.
    GpuPointImages();
    ~GpuPointImages();
    GpuPointImages(const GpuPointImages&) = delete;
    GpuPointImages& operator=(const GpuPointImages&) = delete;

    // Adds the images of `points` (pointImage's, each point's radiance times solid angle summing
    // to its flux for the part of its footprint inside the view) to `frame`, view.width-wide
    // float pixels laid out as `layout` says (by default view.width × view.height RGBA,
    // fisheye::GpuResampler's output), its first three channels, in the points' order. Only
    // pixels of view.region are written (pointSetup). With premultiplyCoverage each image is
    // multiplied by the view's coverage of the pixel (fisheye::rimAlpha for a domemaster), as the
    // resampler's premultiplied colour is. Asynchronous: no wait for the GPU. Throws
    // dustdome::Error for a view wider or taller than 32768 pixels or a layout of other than 3
    // or 4 channels.
    void add(const View& view, std::span<const PointSource> points, const gl::Buffer& frame,
             bool premultiplyCoverage, PointFrame layout = {});

    const GpuPointImageStats& stats() const { return m_stats; }
    // Waits for the GPU around each pass to time it (GpuPointImageStats), for the bench only.
    void setProfiling(bool on) { m_profiling = on; }

private:
    struct Programs;
    struct Buffers;
    const Programs& programs(const RayGenerator* rays);  // null: a linear view's
    gl::ShaderLibrary m_library;
    std::map<std::string, std::unique_ptr<Programs>> m_programs;
    std::unique_ptr<Buffers> m_buffers;
    GpuPointImageStats m_stats;
    bool m_profiling = false;
};

}  // namespace dustdome::render
