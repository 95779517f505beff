// Extremes: the renderer on the GPU (issue 10 item 4), the same sweeps as extremes_render.cpp:
// τ per voxel 0 … 1e4 finite and agreeing with the CPU path, a star dimmed monotonically by more
// dust in front of it, more multires levels only brightening, a camera on a star.
// (core/render/tests/gpu_renderer_test.cpp checks finiteness at a few extremes; the sweeps are new.)
#include "dustdome/gl/context.h"
#include "dustdome/render/cpu_renderer.h"
#include "dustdome/render/channel_table.h"
#include "dustdome/render/gpu_renderer.h"

#include "extremes_scenes.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace dustdome;
using namespace dustdome::render;
using accuracy::testing::allFinite;
using accuracy::testing::makeScene;

namespace {
const volumes::Box& k_box = accuracy::testing::k_extremesBox;
using accuracy::testing::k_tauPerVoxel;
const auto sum = accuracy::testing::channelSum;

class ExtremesGpu : public ::testing::Test {
protected:
    void SetUp() override {
        ctx = gl::HeadlessContext::create();
        software = ctx->info().software;
        gpu = std::make_unique<GpuRenderer>();
    }
    std::unique_ptr<gl::HeadlessContext> ctx;
    std::unique_ptr<GpuRenderer> gpu;
    bool software = true;
};
}  // namespace

TEST_F(ExtremesGpu, DensitySweepIsFiniteAndAgreesWithTheCpu) {
    // Agreement: the CPU and GPU march the same model; float32 against double and the texture
    // filter's weights differ (docs/rendering.md: ~1e-6 of the peak on llvmpipe; hardware keeps
    // 8-bit filter weights, up to 2% of the peak). The sum over the image is compared. The CPU
    // reads the GPU's resampled table (RenderOptics::channelTable), so that this is the kernel's
    // bound; the resampling's is tested in channel_table_test.cpp.
    MarchSettings s;
    s.drawStars = false;
    s.multiresLevels = 1;
    const View view = perspectiveView({{0.2, 0.1, 3.5}, glm::dmat3(1.0)}, 40, 12, 12);
    for (double tau : k_tauPerVoxel) {
        auto t = makeScene(k_box, {8, 8, 8}, [&](glm::dvec3 p) { return 4.0 * tau * (1.0 + 0.5 * std::sin(3 * p.x)); }, {{0.1, 0.0, 0.0}}, 0.6, 0.6, 2);
        const image::Image g = gpu->render(t->scene, view, s);
        RenderScene withGpuTable = t->scene;
        withGpuTable.optics.channelTable = gpu->channelTable();
        const image::Image c = renderCpu(withGpuTable, view, s);
        ASSERT_TRUE(allFinite(g.pixels)) << tau;
        // In nearly empty dust the GPU's table lookup is limited by its float32 texture
        // coordinate: τ enters as a fraction of a row beside the texel-centre offset of half a row,
        // resolved to 2^-24 · 0.5 rows, a relative error of up to 2^-24 · 0.5 · Δτ_row / τ
        // (0.75% at τ = 1e-6 per voxel with rows 0.25 apart; measured 0.36% on llvmpipe). Physically
        // irrelevant (the light is 1e-6 of the dense case) but part of the bound. The rows are the
        // GPU table's, in τ_V.
        const double rowSpacing = gpu->channelTable()->step;
        const double texcoord = tau > 0.0 ? std::ldexp(0.5, -24) * rowSpacing / tau : 0.0;
        for (std::size_t ch = 0; ch < 3; ++ch) {
            const double tol = ((software ? 1e-4 : 0.02) + texcoord) * sum(c, ch) + 1e-30;
            EXPECT_NEAR(sum(g, ch), sum(c, ch), tol) << "tau " << tau << " channel " << ch;
        }
    }
}

TEST_F(ExtremesGpu, DenserDustInFrontOfAStarDimsItMonotonically) {
    MarchSettings s;
    const View view = perspectiveView({{0.0, 0.0, 4.0}, glm::dmat3(1.0)}, 20, 15, 15);
    MarchSettings noStar = s;
    noStar.drawStars = false;
    double previous[3] = {1e300, 1e300, 1e300};
    for (double tau : k_tauPerVoxel) {
        auto t = makeScene(k_box, {8, 8, 8}, [&](glm::dvec3 p) { return p.z > 0.5 ? 4.0 * tau : 0.0; }, {{0, 0, -0.5}}, 0.6, 0.6);
        const image::Image with = gpu->render(t->scene, view, s), without = gpu->render(t->scene, view, noStar);
        ASSERT_TRUE(allFinite(with.pixels)) << tau;
        for (std::size_t c = 0; c < 3; ++c) {
            const double star = sum(with, c) - sum(without, c);
            // float32 sums: allow a relative 1e-5 of the unattenuated star for rounding.
            EXPECT_LE(star, previous[c] + 1e-5 * std::abs(previous[c] == 1e300 ? 0.0 : previous[c]) + 1e-30)
                << "tau " << tau << " channel " << c;
            previous[c] = star;
        }
    }
}

TEST_F(ExtremesGpu, MoreMultiresLevelsOnlyBrighten) {
    for (double tau : {0.0, 1e-3, 1.0, 1e4}) {
        auto t = makeScene(k_box, {16, 16, 16}, [&](glm::dvec3 p) { return 8.0 * tau * (1.2 + std::sin(3 * p.x) * std::cos(2 * p.y)); },
                           {{0.1, 0.0, 0.2}}, 0.6, 0.6, 4);
        const View view = perspectiveView({{0.2, 0.1, 3.5}, glm::dmat3(1.0)}, 40, 16, 16);
        image::Image previous;
        for (int levels = 0; levels <= 3; ++levels) {
            MarchSettings s;
            s.drawStars = false;
            s.multiresLevels = levels;
            // The same samples at every level count: with levels the jitter is off
            // (render_scene.h jittersLevel), so the 0-level image is compared at the midpoints too.
            s.jitter = false;
            const image::Image img = gpu->render(t->scene, view, s);
            ASSERT_TRUE(allFinite(img.pixels));
            if (levels > 0) {
                for (std::size_t i = 0; i < img.pixels.size(); ++i)
                    ASSERT_GE(img.pixels[i], previous.pixels[i] * (1 - 1e-5f)) << "tau " << tau << " levels " << levels;
            }
            previous = img;
        }
    }
}

TEST_F(ExtremesGpu, CameraOnAStarStaysFinite) {
    for (double tau : {0.0, 1.0, 1e4}) {
        auto t = makeScene(k_box, {8, 8, 8}, [&](glm::dvec3) { return 4.0 * tau; }, {{0.125, 0.125, 0.125}, {1.0, 1.0, 1.0}}, 0.6, 0.6, 2);
        MarchSettings s;
        s.multiresLevels = 1;
        for (const glm::dvec3 cam : {glm::dvec3{0.125, 0.125, 0.125}, glm::dvec3{1, 1, 1}})
            for (image::CubeFace f : image::k_cubeFaces) {
                const image::Image img = gpu->render(t->scene, cubeFaceView({cam, glm::dmat3(1.0)}, glm::dmat3(1.0), f, 8), s);
                ASSERT_TRUE(allFinite(img.pixels)) << tau << " face " << int(f);
            }
    }
}

TEST_F(ExtremesGpu, UnterminatedRaysThroughOpaqueDustStayFinite) {
    // The GPU side of ExtremesRenderCpu.UnterminatedRaysThroughOpaqueDustStayFinite: with
    // minTransmittance = 0 the march continues after the transmittance underflows. The GPU path
    // stays finite here (the bug is the CPU path's); this keeps it so.
    image::Image bg(16, 8, {"R", "G", "B"});
    for (float& v : bg.pixels) v = 1.0f;
    const View view = perspectiveView({{0.1, 0.1, 4.0}, glm::dmat3(1.0)}, 30, 4, 4);
    for (double tau : {1e3, 1e4}) {
        auto t = makeScene(k_box, {8, 8, 8}, [&](glm::dvec3) { return 4.0 * tau; }, {{0.0, 0.0, 0.0}}, 0.6, 0.6);
        t->scene.background = &bg;
        MarchSettings s;
        s.minTransmittance = 0.0;
        const image::Image img = gpu->render(t->scene, view, s);
        EXPECT_TRUE(allFinite(img.pixels)) << "tau " << tau;
    }
}
