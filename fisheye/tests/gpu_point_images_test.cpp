// The stars drawn on the GPU (render/gpu_point_images.h) against the CPU's pointImage, the
// reference (render/star_image.h), on every view the frame pipeline draws them on: a domemaster
// after resampling (RGBA, premultiplied by the rim's feathered alpha), a domemaster ray-cast
// directly, a perspective image and a cube image's face (RGB, the ray-cast view's image, its
// region's rows only): the same pixels to float rounding, the same flux per star, the flux
// stable as a star drifts by sub-pixel steps (issue 23 item 5), the same bits from one run to
// the next.
//
// Not tested here: a hardware GPU's sin/cos/exp (llvmpipe's are within a few float ulps; a GPU's
// approximate transcendentals may be less exact: the bound below assumes δθ ≤ 5e-7 rad).
#include "dustdome/fisheye/domemaster.h"
#include "dustdome/fisheye/guides.h"
#include "dustdome/fisheye/domemaster_rays.h"
#include "dustdome/gl/context.h"
#include "dustdome/render/gpu_point_images.h"
#include "dustdome/render/sky_image.h"
#include "dustdome/render/star_image.h"

#include <gtest/gtest.h>

#include <glm/geometric.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <numbers>
#include <vector>

using namespace dustdome;

namespace {
constexpr double k_pi = std::numbers::pi;
constexpr double k_degree = k_pi / 180.0;

// The dome-space direction at elevation e above the horizon and azimuth a from the front toward
// the right (fisheye/guides.h).
glm::dvec3 domeDirection(double elevationDeg, double azimuthDeg) { return fisheye::domeDirectionAt(elevationDeg, azimuthDeg); }

struct ViewCase;

class GpuPointImagesTest : public ::testing::Test {
protected:
    void SetUp() override {
        m_context = gl::HeadlessContext::create();
        m_drawer = std::make_unique<render::GpuPointImages>();
    }

    // A size² domemaster seen by a camera at the origin; a dome-space direction in the world.
    static render::View dome(int size, double rimFeather = 0.0) {
        fisheye::DomemasterSpec spec;
        spec.size = size;
        spec.rimFeather = rimFeather;
        return fisheye::domemasterView(render::RenderCamera{}, spec);
    }
    static glm::dvec3 world(const render::View& view, const glm::dvec3& domeDir) {
        return glm::normalize(view.rayBasis * domeDir);
    }

    // The points added on the GPU to the frame `start` (the case's layout: its region's rows),
    // read back.
    std::vector<float> onGpu(const ViewCase& v, std::span<const render::PointSource> points,
                             const std::vector<float>& start);
    // The CPU's: each point's pointImage added in order (times the rim's alpha where the case
    // premultiplies), as the frame pipeline adds them (sequence/src/frame_renderer.cpp).
    static std::vector<float> onCpu(const ViewCase& v, std::span<const render::PointSource> points,
                                    std::vector<float> frame, std::vector<render::StarImage>* images = nullptr);
    // Σ L_c Ω over a case's frame: the flux it carries in channel c.
    static double flux(const ViewCase& v, const std::vector<float>& frame, int c);

    std::unique_ptr<gl::HeadlessContext> m_context;
    std::unique_ptr<render::GpuPointImages> m_drawer;
};

// A view as the frame pipeline draws stars on it, and its frame's layout.
struct ViewCase {
    const char* name;
    render::View view;
    fisheye::DomemasterSpec spec;  // a domemaster's (size 0: a linear view)
    bool premultiply;              // the resampled domemaster's: times the rim's alpha
    int channels;                  // 4: the resampler's RGBA buffer; 3: a ray-cast view's RGB image
    int firstRow() const { return view.region.y0; }
    int rows() const { return view.region.y1 - view.region.y0; }
    std::size_t index(int x, int y, int c) const {
        return (std::size_t(y - firstRow()) * std::size_t(view.width) + std::size_t(x)) * std::size_t(channels) +
               std::size_t(c);
    }
    std::size_t floats() const { return std::size_t(rows()) * std::size_t(view.width) * std::size_t(channels); }
};

ViewCase resampledDome(int size, double rimFeather) {
    fisheye::DomemasterSpec spec;
    spec.size = size;
    spec.rimFeather = rimFeather;
    return {"resampled domemaster", fisheye::domemasterView(render::RenderCamera{}, spec), spec, true, 4};
}
// The frame pipeline's direct domemaster: its stars added before the rim's alpha (RGB image).
ViewCase directDome(int size) {
    ViewCase v = resampledDome(size, 0.0);
    v.name = "direct domemaster";
    v.premultiply = false;
    v.channels = 3;
    return v;
}
// A perspective image from a turned camera, 60° high, 4:3.
ViewCase perspective() {
    render::RenderCamera camera;
    camera.orientation = glm::dmat3(glm::dvec3(std::cos(0.4), 0, -std::sin(0.4)), glm::dvec3(0, 1, 0),
                                    glm::dvec3(std::sin(0.4), 0, std::cos(0.4)));
    return {"perspective", render::perspectiveView(camera, 60.0, 640, 480), {}, false, 3};
}
// A cube image's face of a tilted dome (cubeToCamera a rotation about x), its region the rows
// a domemaster would need of it (the pipeline draws on the region only).
ViewCase cubeFace() {
    const double t = 20.0 * k_degree;
    const glm::dmat3 tilt(glm::dvec3(1, 0, 0), glm::dvec3(0, std::cos(t), std::sin(t)), glm::dvec3(0, -std::sin(t), std::cos(t)));
    ViewCase v{"cube face", render::cubeFaceView(render::RenderCamera{}, tilt, image::CubeFace::PosX, 512), {}, false, 3};
    v.view.region = {0, 64, 512, 448};
    return v;
}

std::vector<float> GpuPointImagesTest::onGpu(const ViewCase& v, std::span<const render::PointSource> points,
                                             const std::vector<float>& start) {
    const gl::Buffer frame = gl::Buffer::withData(std::span<const float>(start), GL_DYNAMIC_COPY);
    m_drawer->add(v.view, points, frame, v.premultiply, {v.channels, v.firstRow()});
    EXPECT_EQ(glGetError(), GLenum(GL_NO_ERROR));
    return frame.read<float>(start.size());
}

std::vector<float> GpuPointImagesTest::onCpu(const ViewCase& v, std::span<const render::PointSource> points,
                                             std::vector<float> frame, std::vector<render::StarImage>* images) {
    for (const render::PointSource& p : points) {
        render::StarImage img;
        if (!render::pointImage(v.view, p.direction, p.flux, p.footprint, img)) continue;
        for (int y = img.rect.y0; y < img.rect.y1; ++y)
            for (int x = img.rect.x0; x < img.rect.x1; ++x) {
                const float a = v.premultiply ? float(fisheye::rimAlpha(v.spec, {x + 0.5, y + 0.5})) : 1.0f;
                for (int c = 0; c < 3; ++c) frame[v.index(x, y, c)] += a * img.at(x, y, c);
            }
        if (images) images->push_back(std::move(img));
    }
    return frame;
}

double GpuPointImagesTest::flux(const ViewCase& v, const std::vector<float>& frame, int c) {
    double f = 0.0;
    for (int y = v.firstRow(); y < v.firstRow() + v.rows(); ++y)
        for (int x = 0; x < v.view.width; ++x) f += double(frame[v.index(x, y, c)]) * v.view.pixelSolidAngle(x, y);
    return f;
}

// A sky's catalog stars (their glare cut at the display's black, render::skyMinRadiance) and a
// show's star (its whole glare under a ceiling). On a domemaster: at the zenith, on the rim and
// just inside it, on the directions of the cube's upper corners and edges; on a linear view: at
// the centre, the corners, on the edges and just past them (of its region). Then 300 more at
// random places and fluxes over six decades (from a core-only 3σ point to a whole 4° glare): on
// a domemaster at random directions above the horizon, on a linear view at random points of its
// region to 10% past its edges.
struct TestSky {
    std::vector<render::PointSource> special, all;
};
TestSky testSky(const render::View& view) {
    const double m = render::skyMinRadiance(1.0);
    // A linear view's direction through normalized point (u, v), as the view continues past its
    // edges; a domemaster's dome-space direction in the world.
    // (u, v) in [−1, 1]² over the view's region (a cube face's rows that a domemaster needs).
    const double u0 = 2.0 * view.region.x0 / view.width - 1.0, u1 = 2.0 * view.region.x1 / view.width - 1.0;
    const double v0 = 2.0 * view.region.y0 / view.height - 1.0, v1 = 2.0 * view.region.y1 / view.height - 1.0;
    auto at = [&](double u, double v) {
        glm::dvec3 d;
        EXPECT_TRUE(view.directionPastEdge(u0 + 0.5 * (u + 1.0) * (u1 - u0), v0 + 0.5 * (v + 1.0) * (v1 - v0), d));
        return d;
    };
    auto inWorld = [&](const glm::dvec3& domeDir) { return glm::normalize(view.rayBasis * domeDir); };
    auto catalog = [&](const glm::dvec3& dir, double f) {
        return render::PointSource{dir, {f, 0.8 * f, 0.5 * f}, render::PointFootprint{m}};
    };
    TestSky sky;
    const bool isDome = view.rays != nullptr;
    // The show's star: glare M (1 − e^(−L/M)) under M = 0.2, its level capped (its linear glare
    // peaks near 8): both parts of the ceiling at work.
    sky.special.push_back({isDome ? inWorld(domeDirection(52.0, 31.0)) : at(0.3, -0.2), {1e-2, 1.2e-2, 1.5e-2},
                           render::PointFootprint{0.0, 0.2}});
    if (isDome) {
        sky.special.push_back(catalog(inWorld(domeDirection(90.0, 0.0)), 3e-5));
        for (const double a : {20.0, 110.0, 250.0}) sky.special.push_back(catalog(inWorld(domeDirection(0.0, a)), 2e-6));
        sky.special.push_back(catalog(inWorld(domeDirection(0.5, 300.0)), 1e-4));
        for (const double sx : {-1.0, 1.0})
            for (const double sz : {-1.0, 1.0}) sky.special.push_back(catalog(inWorld({sx, 1.0, sz}), 5e-6));
        sky.special.push_back(catalog(inWorld({1.0, 1.0, 0.0}), 5e-7));
        sky.special.push_back(catalog(inWorld({0.0, 1.0, -1.0}), 5e-8));
    } else {
        sky.special.push_back(catalog(at(0.0, 0.0), 3e-5));
        for (const double su : {-1.0, 1.0})
            for (const double sv : {-1.0, 1.0}) sky.special.push_back(catalog(at(su, sv), 5e-6));
        sky.special.push_back(catalog(at(1.0, 0.1), 1e-4));
        sky.special.push_back(catalog(at(-0.2, -1.0), 2e-6));
        sky.special.push_back(catalog(at(1.004, -0.5), 5e-7));
        sky.special.push_back(catalog(at(0.4, 1.003), 5e-8));
    }
    sky.all = sky.special;
    std::uint64_t state = 12345;
    auto next = [&] {  // SplitMix64 (Steele et al. 2014)
        std::uint64_t z = (state += 0x9e3779b97f4a7c15ull);
        z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
        z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
        return double((z ^ (z >> 31)) >> 11) * 0x1.0p-53;
    };
    for (int i = 0; i < 300; ++i) {
        const double r1 = next(), r2 = next();
        const glm::dvec3 dir = isDome ? inWorld(domeDirection(std::asin(r1) / k_degree, 360.0 * r2))
                                      : at(2.2 * r1 - 1.1, 2.2 * r2 - 1.1);
        sky.all.push_back(catalog(dir, std::pow(10.0, -9.0 + 6.0 * next())));
    }
    return sky;
}

// How closely the GPU's frame carries a point's flux in channel c, as the CPU's does: 1e-5 (float
// sums, normalized so that the whole footprint carries the flux exactly), and, for a point whose
// footprint the rim (a domemaster's) or the edge of the view's region (a linear view's) cuts,
// what the point's position in float changes: the part inside moves by δθ times the flux per
// radian across the cut's line, at most F / (√(2π) σ) for the Gaussian core (its
// one-dimensional marginal's peak), with δθ ≤ 5e-7 rad (a few float ulps of the unit vectors;
// measured: 5.6e-8 at 2K, 4.6e-5 of F).
double fluxTolerance(const render::View& view, const render::PointSource& p, int c) {
    const double f = c == 0 ? p.flux.r : c == 1 ? p.flux.g : p.flux.b;
    render::PointSetup s;
    if (!render::pointSetup(view, p.direction, p.flux, p.footprint, s)) return 0.0;
    bool cut = s.box.x0 != s.out.x0 || s.box.y0 != s.out.y0 || s.box.x1 != s.out.x1 || s.box.y1 != s.out.y1;
    if (view.rays) {
        const double elevation = std::asin(std::clamp(glm::normalize(s.target).y, -1.0, 1.0));  // dome space, tilt 0
        cut = elevation < s.radius;
    }
    return 1e-5 * f + (cut ? f * 5e-7 / (std::sqrt(2.0 * k_pi) * s.sigma) : 0.0);
}

// A background like a rendered nebula's over the case's rows: on a resampled domemaster
// premultiplied colour and alpha inside the circle.
std::vector<float> background(const ViewCase& v) {
    std::vector<float> frame(v.floats(), 0.0f);
    for (int y = v.firstRow(); y < v.firstRow() + v.rows(); ++y)
        for (int x = 0; x < v.view.width; ++x) {
            const float a = v.premultiply ? float(fisheye::rimAlpha(v.spec, {x + 0.5, y + 0.5})) : 1.0f;
            frame[v.index(x, y, 0)] = a * 1e-3f * float(x % 7);
            frame[v.index(x, y, 1)] = a * 2e-3f;
            frame[v.index(x, y, 2)] = a * 1e-3f * float(y % 5);
            if (v.channels == 4) frame[v.index(x, y, 3)] = a;
        }
    return frame;
}
// A frame of zeros over the case's rows.
std::vector<float> zeros(const ViewCase& v) { return std::vector<float>(v.floats(), 0.0f); }

// Every view the frame pipeline draws stars on (sequence/src/frame_renderer.cpp).
std::vector<ViewCase> everyView() {
    return {resampledDome(1024, 4.0), directDome(1024), perspective(), cubeFace()};
}

}  // namespace

TEST_F(GpuPointImagesTest, TheFrameIsTheCpusToFloatRounding) {
    // Each view: the resampled domemaster at 1K with its rim feathered by 4 pixels (the frame's
    // alpha premultiplies the stars), the direct domemaster, a perspective image and a cube
    // image's face (the rows of its region). Bound per pixel and channel: the background's and
    // the sums' rounding, 1e-5 of the value, plus what the float angle changes: δL ≤ |∂L/∂θ| δθ,
    // and |∂G/∂θ| ≤ e^(−1/2)/σ (the Gaussian core's steepest slope), with δθ ≤ 5e-7 rad (a few
    // float ulps of the unit vectors' components), and the peak is at most e^(0.92) ≈ 2.5 times
    // the star's brightest pixel (a pixel centre within 0.71 pixel = 1.36σ of the star): so
    // 2.5 e^(−1/2) 5e-7 / σ of the star's brightest pixel, and at least 1e-3 of it (at 1K on a
    // domemaster σ ≥ 1.6e-3 rad gives 4.7e-4; the smaller pixels of the linear views' corners
    // give up to 1.4e-3). Pixels within 1e-6 rad (float rounding of θ) of a cut (the core's, the
    // glare's, the footprint's radius) may fall on the other side of it on the GPU, a step of the
    // value there; they are counted, not bounded.
    for (const ViewCase& v : everyView()) {
        SCOPED_TRACE(v.name);
        const render::View& view = v.view;
        const TestSky sky = testSky(view);
        const std::vector<float> start = background(v);
        const std::vector<float> cpu = onCpu(v, sky.all, start);
        const std::vector<float> gpu = onGpu(v, sky.all, start);

        // Each pixel's bound and the cuts near it, star by star.
        const std::size_t n = std::size_t(view.width) * std::size_t(v.rows());
        auto pixel = [&](int x, int y) { return std::size_t(y - v.firstRow()) * std::size_t(view.width) + std::size_t(x); };
        std::vector<double> bound(n * 3, 0.0);
        std::vector<char> nearCut(n, 0);
        for (const render::PointSource& p : sky.all) {
            render::StarImage img;
            render::PointSetup s;
            if (!render::pointImage(view, p.direction, p.flux, p.footprint, img) ||
                !render::pointSetup(view, p.direction, p.flux, p.footprint, s))
                continue;
            const double angleBound = std::max(1e-3, 2.5 * std::exp(-0.5) * 5e-7 / s.sigma);
            double brightest[3] = {0, 0, 0};
            for (int y = img.rect.y0; y < img.rect.y1; ++y)
                for (int x = img.rect.x0; x < img.rect.x1; ++x)
                    for (int c = 0; c < 3; ++c) brightest[c] = std::max(brightest[c], double(img.at(x, y, c)));
            for (int y = img.rect.y0; y < img.rect.y1; ++y)
                for (int x = img.rect.x0; x < img.rect.x1; ++x) {
                    const std::size_t k = pixel(x, y);
                    for (int c = 0; c < 3; ++c)
                        bound[k * 3 + std::size_t(c)] += 1e-5 * std::abs(double(img.at(x, y, c))) + angleBound * brightest[c];
                    glm::dvec3 d;
                    if (!view.directionPastEdge(2.0 * (x + 0.5) / view.width - 1.0, 2.0 * (y + 0.5) / view.height - 1.0, d))
                        continue;
                    const double theta = std::acos(std::clamp(glm::dot(d, p.direction), -1.0, 1.0));
                    for (const double cut : {s.coreRadius, s.haloRadius, s.radius})
                        if (std::abs(theta - cut) < 1e-6) nearCut[k] = 1;
                }
        }
        int outside = 0, flipped = 0, changed = 0;
        double worst = 0.0, tightest = 0.0;  // tightest: the largest difference over its bound within it
        const std::size_t channels = std::size_t(v.channels);
        for (std::size_t k = 0; k < n; ++k) {
            bool flip = false;
            for (std::size_t c = 0; c < channels; ++c) {
                const double a = cpu[k * channels + c], b = gpu[k * channels + c];
                if (a != double(start[k * channels + c])) ++changed;
                const double allowed = 2.4e-7 * std::abs(a) + (c < 3 ? bound[k * 3 + c] : 0.0);
                if (std::abs(a - b) <= allowed) {
                    if (c < 3 && !nearCut[k]) tightest = std::max(tightest, std::abs(a - b) / std::max(allowed, 1e-300));
                    continue;
                }
                if (nearCut[k]) {
                    flip = true;
                    continue;
                }
                ++outside;
                worst = std::max(worst, std::abs(a - b) / std::max(allowed, 1e-30));
                if (outside <= 5)
                    ADD_FAILURE() << "pixel (" << k % std::size_t(view.width) << ", " << v.firstRow() + int(k / std::size_t(view.width))
                                  << ") channel " << c << ": CPU " << a << ", GPU " << b << ", bound " << allowed;
            }
            flipped += flip ? 1 : 0;
        }
        std::printf("%s: largest difference over its bound: %.3g; %d pixels on a cut, %d values drawn\n", v.name,
                    tightest, flipped, changed);
        EXPECT_EQ(outside, 0) << "worst: " << worst << " times its bound";
        EXPECT_GT(changed, 10000) << "the stars drew something";
        EXPECT_LE(flipped, 10) << "pixels on a cut";
        // The whole frame's flux of the stars, in each channel, within the stars' fluxTolerance.
        for (int c = 0; c < 3; ++c) {
            const double f0 = flux(v, start, c);
            double tolerance = 0.0;
            for (const render::PointSource& p : sky.all) tolerance += fluxTolerance(view, p, c);
            EXPECT_NEAR(flux(v, gpu, c) - f0, flux(v, cpu, c) - f0, tolerance) << "channel " << c;
        }
    }
}

TEST_F(GpuPointImagesTest, EachStarsFluxIsTheCpus) {
    // One star at a time, each of the special places (the show's star with its ceiling; on a
    // domemaster the zenith, the rim and just inside, the cube's corners and edges; on a linear
    // view the centre, the corners, the edges and just past them), on 1K and 2K domes without
    // feather and every other view: the flux the GPU's frame carries is the CPU's within
    // fluxTolerance (1e-5, float sums of up to ~30,000 terms, each part normalized so that the
    // whole footprint carries the flux exactly; more for a star cut by the rim or the edge,
    // whose part inside moves with its position).
    std::vector<ViewCase> views = {resampledDome(1024, 0.0), resampledDome(2048, 0.0)};
    for (const ViewCase& v : everyView())
        if (!v.premultiply) views.push_back(v);
    for (const ViewCase& v : views) {
        const TestSky sky = testSky(v.view);
        for (std::size_t i = 0; i < sky.special.size(); ++i) {
            const std::span<const render::PointSource> one(&sky.special[i], 1);
            const std::vector<float> cpu = onCpu(v, one, zeros(v)), gpu = onGpu(v, one, zeros(v));
            for (int c = 0; c < 3; ++c) {
                const double fc = flux(v, cpu, c), fg = flux(v, gpu, c);
                EXPECT_GT(fc, 0.0) << v.name << ", star " << i;
                EXPECT_NEAR(fg, fc, fluxTolerance(v.view, sky.special[i], c))
                    << v.name << " " << v.view.width << " px, star " << i << ", channel " << c;
            }
        }
    }
}

TEST_F(GpuPointImagesTest, TheFluxIsStableAsAStarDriftsBySubPixelSteps) {
    // Issue 23 item 5 on the GPU: twenty steps of a tenth of a pixel along a diagonal, a catalog
    // star (glare cut where invisible) and a show star (its whole glare under a ceiling), on a
    // 1K dome and on each linear view (from the pixel at 0.6 W, 0.4 H): each frame carries the
    // star's flux within 1e-5 (float sums), so frame to frame far within the 1%.
    const int size = 1024;
    const double pixel = k_pi / size;
    for (const ViewCase& v : {resampledDome(size, 0.0), perspective(), cubeFace()}) {
        for (const render::PointFootprint footprint :
             {render::PointFootprint{render::skyMinRadiance(1.0)}, render::PointFootprint{0.0, 0.2}}) {
            const double f = footprint.glareCeiling > 0.0 ? 1e-2 : 1e-5;
            for (int step = 0; step < 20; ++step) {
                glm::dvec3 dir;
                if (v.view.rays) {
                    const double e = 60.0 - step * 0.1 * pixel / k_degree, a = 33.0 + step * 0.07 * pixel / k_degree;
                    dir = world(v.view, domeDirection(e, a));
                } else {
                    const double px = 0.6 * v.view.width + 0.1 * step, py = 0.4 * v.view.height + 0.07 * step;
                    ASSERT_TRUE(v.view.directionPastEdge(2.0 * px / v.view.width - 1.0, 2.0 * py / v.view.height - 1.0, dir));
                }
                const render::PointSource p{dir, {f, f, f}, footprint};
                const std::vector<float> gpu = onGpu(v, {&p, 1}, zeros(v));
                EXPECT_NEAR(flux(v, gpu, 1), f, 1e-5 * f)
                    << v.name << ", step " << step << ", ceiling " << footprint.glareCeiling;
            }
        }
    }
}

TEST_F(GpuPointImagesTest, TheSameBitsEveryRun) {
    // Each pixel adds its stars in their order (the drawing's layers): no race, no order that
    // depends on threads.
    for (const ViewCase& v : {resampledDome(512, 4.0), directDome(512), perspective(), cubeFace()}) {
        const TestSky sky = testSky(v.view);
        const std::vector<float> start = background(v);
        const std::vector<float> a = onGpu(v, sky.all, start), b = onGpu(v, sky.all, start);
        EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(float)), 0) << v.name;
        EXPECT_NE(std::memcmp(a.data(), start.data(), a.size() * sizeof(float)), 0) << v.name;
    }
}

TEST_F(GpuPointImagesTest, AFrameOfTwoChannelsIsRefusedWithAReason) {
    const render::View view = render::perspectiveView(render::RenderCamera{}, 60.0, 64, 64);
    const gl::Buffer frame = gl::Buffer::ofSize(64 * 64 * 16);
    const render::PointSource p{{0, 0, -1}, {1, 1, 1}, {}};
    try {
        m_drawer->add(view, {&p, 1}, frame, false, {2, 0});
        ADD_FAILURE() << "no error";
    } catch (const Error& e) {
        EXPECT_STREQ(e.what(), "the stars' GPU drawing adds to frames of 3 or 4 channels (got 2)");
    }
}
