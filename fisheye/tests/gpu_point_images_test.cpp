// The stars drawn on the GPU (render/gpu_point_images.h) against the CPU's pointImage, the
// reference (render/star_image.h), on domemasters as the frame pipeline draws them after
// resampling: the same pixels to float rounding, the same flux per star, the flux stable as a
// star drifts by sub-pixel steps (issue 23 item 5), the same bits from one run to the next.
//
// Not tested here: linear views (the GPU drawing takes ray generators only; their stars stay on
// the CPU), a hardware GPU's sin/cos/exp (llvmpipe's are within a few float ulps; a GPU's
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

    // The points added on the GPU to a frame of RGBA pixels `start` (row-major), read back.
    std::vector<float> onGpu(const render::View& view, std::span<const render::PointSource> points,
                             const std::vector<float>& start) {
        const gl::Buffer frame = gl::Buffer::withData(std::span<const float>(start), GL_DYNAMIC_COPY);
        m_drawer->add(view, points, frame, true);
        EXPECT_EQ(glGetError(), GLenum(GL_NO_ERROR));
        return frame.read<float>(start.size());
    }

    // The CPU's: each point's pointImage added in order, times the rim's alpha, as the frame
    // pipeline adds them (sequence/src/frame_renderer.cpp, addDomeStars).
    static std::vector<float> onCpu(const render::View& view, const fisheye::DomemasterSpec& spec,
                                    std::span<const render::PointSource> points, std::vector<float> frame,
                                    std::vector<render::StarImage>* images = nullptr) {
        for (const render::PointSource& p : points) {
            render::StarImage img;
            if (!render::pointImage(view, p.direction, p.flux, p.footprint, img)) continue;
            for (int y = img.rect.y0; y < img.rect.y1; ++y)
                for (int x = img.rect.x0; x < img.rect.x1; ++x) {
                    const float a = float(fisheye::rimAlpha(spec, {x + 0.5, y + 0.5}));
                    for (int c = 0; c < 3; ++c)
                        frame[(std::size_t(y) * std::size_t(view.width) + std::size_t(x)) * 4 + std::size_t(c)] +=
                            a * img.at(x, y, c);
                }
            if (images) images->push_back(std::move(img));
        }
        return frame;
    }

    // Σ L_c Ω over an RGBA frame: the flux it carries in channel c.
    static double flux(const render::View& view, const std::vector<float>& frame, int c) {
        // The pixels' solid angles, once per view size.
        static std::vector<double> omega;
        static int omegaSize = 0;
        if (omegaSize != view.width) {
            omega.resize(std::size_t(view.width) * std::size_t(view.height));
            for (int y = 0; y < view.height; ++y)
                for (int x = 0; x < view.width; ++x)
                    omega[std::size_t(y) * std::size_t(view.width) + std::size_t(x)] = view.pixelSolidAngle(x, y);
            omegaSize = view.width;
        }
        double f = 0.0;
        for (std::size_t k = 0; k < omega.size(); ++k) f += double(frame[k * 4 + std::size_t(c)]) * omega[k];
        return f;
    }

    std::unique_ptr<gl::HeadlessContext> m_context;
    std::unique_ptr<render::GpuPointImages> m_drawer;
};

// A sky's catalog stars (their glare cut at the display's black, render::skyMinRadiance) and a
// show's star (its whole glare under a ceiling): at the zenith, on the rim and just inside it,
// on the directions of the cube's upper corners and edges, and 300 more at random directions and
// fluxes over six decades (from a core-only 3σ point to a whole 4° glare).
struct TestSky {
    std::vector<render::PointSource> special, all;
};
TestSky testSky(const render::View& view) {
    const double m = render::skyMinRadiance(1.0);
    auto catalog = [&](const glm::dvec3& domeDir, double f) {
        return render::PointSource{glm::normalize(view.rayBasis * domeDir), {f, 0.8 * f, 0.5 * f},
                                   render::PointFootprint{m}};
    };
    TestSky sky;
    // The show's star: glare M (1 − e^(−L/M)) under M = 0.2, its level capped (its linear glare
    // peaks near 8): both parts of the ceiling at work.
    sky.special.push_back({glm::normalize(view.rayBasis * domeDirection(52.0, 31.0)), {1e-2, 1.2e-2, 1.5e-2},
                           render::PointFootprint{0.0, 0.2}});
    sky.special.push_back(catalog(domeDirection(90.0, 0.0), 3e-5));
    for (const double a : {20.0, 110.0, 250.0}) sky.special.push_back(catalog(domeDirection(0.0, a), 2e-6));
    sky.special.push_back(catalog(domeDirection(0.5, 300.0), 1e-4));
    for (const double sx : {-1.0, 1.0})
        for (const double sz : {-1.0, 1.0}) sky.special.push_back(catalog({sx, 1.0, sz}, 5e-6));
    sky.special.push_back(catalog({1.0, 1.0, 0.0}, 5e-7));
    sky.special.push_back(catalog({0.0, 1.0, -1.0}, 5e-8));
    sky.all = sky.special;
    std::uint64_t state = 12345;
    auto next = [&] {  // SplitMix64 (Steele et al. 2014)
        std::uint64_t z = (state += 0x9e3779b97f4a7c15ull);
        z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
        z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
        return double((z ^ (z >> 31)) >> 11) * 0x1.0p-53;
    };
    for (int i = 0; i < 300; ++i) {
        const double e = std::asin(next()) / k_degree, a = 360.0 * next();
        sky.all.push_back(catalog(domeDirection(e, a), std::pow(10.0, -9.0 + 6.0 * next())));
    }
    return sky;
}

// How closely the GPU's frame carries a point's flux in channel c, as the CPU's does: 1e-5 (float
// sums, normalized so that the whole footprint carries the flux exactly), and, for a point whose
// footprint the rim cuts, what the point's position in float changes: the part inside moves by
// δθ times the flux per radian across the rim's line, at most F / (√(2π) σ) for the Gaussian
// core (its one-dimensional marginal's peak), with δθ ≤ 5e-7 rad (a few float ulps of the unit
// vectors; measured: 5.6e-8 at 2K, 4.6e-5 of F).
double fluxTolerance(const render::View& view, const render::PointSource& p, int c) {
    const double f = c == 0 ? p.flux.r : c == 1 ? p.flux.g : p.flux.b;
    render::PointSetup s;
    if (!render::pointSetup(view, p.direction, p.flux, p.footprint, s)) return 0.0;
    const double elevation = std::asin(std::clamp(glm::normalize(s.target).y, -1.0, 1.0));  // dome space, tilt 0
    const double rim = elevation < s.radius ? f * 5e-7 / (std::sqrt(2.0 * k_pi) * s.sigma) : 0.0;
    return 1e-5 * f + rim;
}

// A background like a resampled nebula's: premultiplied colour and alpha inside the circle.
std::vector<float> background(const fisheye::DomemasterSpec& spec) {
    std::vector<float> frame(std::size_t(spec.size) * std::size_t(spec.size) * 4, 0.0f);
    for (int y = 0; y < spec.size; ++y)
        for (int x = 0; x < spec.size; ++x) {
            const float a = float(fisheye::rimAlpha(spec, {x + 0.5, y + 0.5}));
            float* p = &frame[(std::size_t(y) * std::size_t(spec.size) + std::size_t(x)) * 4];
            p[0] = a * 1e-3f * float(x % 7);
            p[1] = a * 2e-3f;
            p[2] = a * 1e-3f * float(y % 5);
            p[3] = a;
        }
    return frame;
}

}  // namespace

TEST_F(GpuPointImagesTest, TheFrameIsTheCpusToFloatRounding) {
    // 1K, rim feathered by 4 pixels (the frame's alpha premultiplies the stars). Bound per pixel
    // and channel: the background's and the sums' rounding, 1e-5 of the value, plus what the
    // float angle changes: δL ≤ |∂L/∂θ| δθ, and |∂G/∂θ| ≤ e^(−1/2)/σ (the Gaussian core's
    // steepest slope), with δθ ≤ 5e-7 rad (a few float ulps of the unit vectors' components);
    // with σ ≥ 1.6e-3 rad at 1K that is ≤ 1.9e-4 of the core's peak, and the peak is at most
    // e^(0.92) ≈ 2.5 times the star's brightest pixel (a pixel centre within 0.71 pixel = 1.36σ
    // of the star): so 1e-3 of the star's brightest pixel. Pixels within 1e-6 rad (float
    // rounding of θ) of a cut (the core's, the glare's, the footprint's radius) may fall on the
    // other side of it on the GPU, a step of the value there; they are counted, not bounded.
    const render::View view = dome(1024, 4.0);
    fisheye::DomemasterSpec spec;
    spec.size = 1024;
    spec.rimFeather = 4.0;
    const TestSky sky = testSky(view);
    const std::vector<float> start = background(spec);
    std::vector<render::StarImage> images;
    const std::vector<float> cpu = onCpu(view, spec, sky.all, start, &images);
    const std::vector<float> gpu = onGpu(view, sky.all, start);

    // Each pixel's bound and the cuts near it, star by star.
    const std::size_t n = std::size_t(view.width) * std::size_t(view.height);
    std::vector<double> bound(n * 3, 0.0);
    std::vector<char> nearCut(n, 0);
    for (const render::PointSource& p : sky.all) {
        render::StarImage img;
        render::PointSetup s;
        if (!render::pointImage(view, p.direction, p.flux, p.footprint, img) ||
            !render::pointSetup(view, p.direction, p.flux, p.footprint, s))
            continue;
        double brightest[3] = {0, 0, 0};
        for (int y = img.rect.y0; y < img.rect.y1; ++y)
            for (int x = img.rect.x0; x < img.rect.x1; ++x)
                for (int c = 0; c < 3; ++c) brightest[c] = std::max(brightest[c], double(img.at(x, y, c)));
        for (int y = img.rect.y0; y < img.rect.y1; ++y)
            for (int x = img.rect.x0; x < img.rect.x1; ++x) {
                const std::size_t k = std::size_t(y) * std::size_t(view.width) + std::size_t(x);
                for (int c = 0; c < 3; ++c)
                    bound[k * 3 + std::size_t(c)] += 1e-5 * std::abs(double(img.at(x, y, c))) + 1e-3 * brightest[c];
                glm::dvec3 d;
                if (!view.directionPastEdge(2.0 * (x + 0.5) / view.width - 1.0, 2.0 * (y + 0.5) / view.height - 1.0, d))
                    continue;
                const double theta = std::acos(std::clamp(glm::dot(d, p.direction), -1.0, 1.0));
                for (const double cut : {s.coreRadius, s.haloRadius, s.radius})
                    if (std::abs(theta - cut) < 1e-6) nearCut[k] = 1;
            }
    }
    int outside = 0, flipped = 0, changed = 0;
    double worst = 0.0;
    for (std::size_t k = 0; k < n; ++k) {
        bool flip = false;
        for (std::size_t c = 0; c < 4; ++c) {
            const double a = cpu[k * 4 + c], b = gpu[k * 4 + c];
            if (a != double(start[k * 4 + c])) ++changed;
            const double allowed = 2.4e-7 * std::abs(a) + (c < 3 ? bound[k * 3 + c] : 0.0);
            if (std::abs(a - b) <= allowed) continue;
            if (nearCut[k]) {
                flip = true;
                continue;
            }
            ++outside;
            worst = std::max(worst, std::abs(a - b) / std::max(allowed, 1e-30));
            if (outside <= 5)
                ADD_FAILURE() << "pixel (" << k % std::size_t(view.width) << ", " << k / std::size_t(view.width)
                              << ") channel " << c << ": CPU " << a << ", GPU " << b << ", bound " << allowed;
        }
        flipped += flip ? 1 : 0;
    }
    double tightest = 0.0;  // the largest difference over its bound among the pixels within it
    for (std::size_t k = 0; k < n; ++k)
        for (std::size_t c = 0; c < 3; ++c)
            if (!nearCut[k])
                tightest = std::max(tightest, std::abs(double(cpu[k * 4 + c]) - double(gpu[k * 4 + c])) /
                                                  (2.4e-7 * std::abs(double(cpu[k * 4 + c])) + bound[k * 3 + c]));
    std::printf("largest difference over its bound: %.3g; %d pixels on a cut\n", tightest, flipped);
    EXPECT_EQ(outside, 0) << "worst: " << worst << " times its bound";
    EXPECT_GT(changed, 10000) << "the stars drew something";
    EXPECT_LE(flipped, 10) << "pixels on a cut";
    // The whole frame's flux of the stars, in each channel, within the stars' fluxTolerance.
    for (int c = 0; c < 3; ++c) {
        const double f0 = flux(view, start, c);
        double tolerance = 0.0;
        for (const render::PointSource& p : sky.all) tolerance += fluxTolerance(view, p, c);
        EXPECT_NEAR(flux(view, gpu, c) - f0, flux(view, cpu, c) - f0, tolerance) << "channel " << c;
    }
}

TEST_F(GpuPointImagesTest, EachStarsFluxIsTheCpus) {
    // One star at a time, each of the special places (the show's star with its ceiling, the
    // zenith, the rim and just inside, the cube's corners and edges), on 1K and 2K domes without
    // feather: the flux the GPU's frame carries is the CPU's within fluxTolerance (1e-5, float
    // sums of up to ~30,000 terms, each part normalized so that the whole footprint carries the
    // flux exactly; more for a star cut by the rim, whose part inside moves with its position).
    for (const int size : {1024, 2048}) {
        const render::View view = dome(size);
        fisheye::DomemasterSpec spec;
        spec.size = size;
        const std::vector<float> zero(std::size_t(size) * std::size_t(size) * 4, 0.0f);
        const TestSky sky = testSky(view);
        for (std::size_t i = 0; i < sky.special.size(); ++i) {
            const std::span<const render::PointSource> one(&sky.special[i], 1);
            const std::vector<float> cpu = onCpu(view, spec, one, zero), gpu = onGpu(view, one, zero);
            for (int c = 0; c < 3; ++c) {
                const double fc = flux(view, cpu, c), fg = flux(view, gpu, c);
                EXPECT_GT(fc, 0.0) << "star " << i;
                EXPECT_NEAR(fg, fc, fluxTolerance(view, sky.special[i], c)) << size << " px, star " << i << ", channel " << c;
            }
        }
    }
}

TEST_F(GpuPointImagesTest, TheFluxIsStableAsAStarDriftsBySubPixelSteps) {
    // Issue 23 item 5 on the GPU: twenty steps of a tenth of a pixel along a diagonal, a catalog
    // star (glare cut where invisible) and a show star (its whole glare under a ceiling), on a
    // 1K dome: each frame carries the star's flux within 1e-5 (float sums), so frame to frame
    // far within the 1%.
    const int size = 1024;
    const render::View view = dome(size);
    const std::vector<float> zero(std::size_t(size) * std::size_t(size) * 4, 0.0f);
    const double pixel = k_pi / size;
    for (const render::PointFootprint footprint :
         {render::PointFootprint{render::skyMinRadiance(1.0)}, render::PointFootprint{0.0, 0.2}}) {
        const double f = footprint.glareCeiling > 0.0 ? 1e-2 : 1e-5;
        for (int step = 0; step < 20; ++step) {
            const double e = 60.0 - step * 0.1 * pixel / k_degree, a = 33.0 + step * 0.07 * pixel / k_degree;
            const render::PointSource p{world(view, domeDirection(e, a)), {f, f, f}, footprint};
            const std::vector<float> gpu = onGpu(view, {&p, 1}, zero);
            EXPECT_NEAR(flux(view, gpu, 1), f, 1e-5 * f) << "step " << step << ", ceiling " << footprint.glareCeiling;
        }
    }
}

TEST_F(GpuPointImagesTest, TheSameBitsEveryRun) {
    // Each pixel adds its stars in their order: no race, no order that depends on threads.
    const render::View view = dome(512);
    fisheye::DomemasterSpec spec;
    spec.size = 512;
    const TestSky sky = testSky(view);
    const std::vector<float> start = background(spec);
    const std::vector<float> a = onGpu(view, sky.all, start), b = onGpu(view, sky.all, start);
    EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(float)), 0);
    EXPECT_NE(std::memcmp(a.data(), start.data(), a.size() * sizeof(float)), 0);
}

TEST_F(GpuPointImagesTest, ALinearViewIsRefusedWithAReason) {
    const render::View view = render::perspectiveView(render::RenderCamera{}, 60.0, 64, 64);
    const gl::Buffer frame = gl::Buffer::ofSize(64 * 64 * 16);
    const render::PointSource p{{0, 0, -1}, {1, 1, 1}, {}};
    try {
        m_drawer->add(view, {&p, 1}, frame, false);
        ADD_FAILURE() << "no error";
    } catch (const Error& e) {
        EXPECT_STREQ(e.what(), "the stars' GPU drawing needs a view with a ray generator (a domemaster); "
                               "a linear view's stars are drawn on the CPU");
    }
}
