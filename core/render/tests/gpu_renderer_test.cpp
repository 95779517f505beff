// The GPU ray-caster against the CPU reference on llvmpipe (OpenColorIO's GPU tests do the same
// with explicit tolerances): outside and inside cameras, one and many stars, emission, multires,
// cube faces, and the extremes.
#include "dustdome/gl/context.h"
#include "dustdome/render/cpu_renderer.h"
#include "dustdome/render/gpu_renderer.h"

#include "test_scenes.h"

#include <gtest/gtest.h>

#include <glm/gtc/matrix_transform.hpp>

#include <cmath>

using namespace dustdome;
using namespace dustdome::render;
using namespace dustdome::render::testing;

namespace {
const volumes::Box k_box{{-1, -1, -1}, {2, 2, 2}};

// A clumpy nebula: a shell with angular structure, so every texture is non-trivial.
double clumpy(glm::dvec3 p) {
    const double r = glm::length(p);
    const double shell = std::exp(-std::pow((r - 0.55) / 0.15, 2));
    return 3.0 * shell * (1.0 + 0.8 * std::sin(7 * p.x) * std::cos(5 * p.y + 1.0)) + 0.05;
}

struct Diff {
    double maxAbs = 0, maxRef = 0, sumAbs = 0, sumRef = 0;
};
Diff compare(const image::Image& gpu, const image::Image& cpu) {
    Diff d;
    EXPECT_EQ(gpu.width, cpu.width);
    EXPECT_EQ(gpu.height, cpu.height);
    for (std::size_t i = 0; i < cpu.pixels.size(); ++i) {
        EXPECT_TRUE(std::isfinite(gpu.pixels[i])) << i;
        const double e = std::abs(double(gpu.pixels[i]) - double(cpu.pixels[i]));
        d.maxAbs = std::max(d.maxAbs, e);
        d.maxRef = std::max(d.maxRef, double(cpu.pixels[i]));
        d.sumAbs += e;
        d.sumRef += std::abs(double(cpu.pixels[i]));
    }
    return d;
}

// The agreement bound. Both paths march the same steps with the same model; they differ by
// float32 against double arithmetic and by the GPU's texture filtering. On llvmpipe (CI) the
// filter weights are float, and ~100-step float32 sums agree to ~1e-6 (measured: worst pixel
// 7e-6 of the peak); allow 1e-4. Hardware GPUs keep trilinear weights to 8 bits (NVIDIA; the
// GL spec lets them be that coarse), an error of up to 1/256 of the local texel-to-texel change:
// there 1% on average and 2% of the peak at worst.
bool g_softwareGl = true;
void expectAgreement(const Diff& d, const char* what) {
    ::testing::Test::RecordProperty(std::string(what) + " mean relative", std::to_string(d.sumAbs / d.sumRef));
    ::testing::Test::RecordProperty(std::string(what) + " worst / peak", std::to_string(d.maxAbs / d.maxRef));
    const double mean = g_softwareGl ? 1e-4 : 0.01, worst = g_softwareGl ? 1e-4 : 0.02;
    EXPECT_GT(d.maxRef, 0.0) << what;
    EXPECT_LT(d.sumAbs / d.sumRef, mean) << what << ": mean relative difference";
    EXPECT_LT(d.maxAbs, worst * d.maxRef) << what << ": worst pixel, relative to the peak";
}

class GpuRendererTest : public ::testing::Test {
protected:
    void SetUp() override {
        ctx = gl::HeadlessContext::create();
        g_softwareGl = ctx->info().software;
        gpu = std::make_unique<GpuRenderer>();
    }
    std::unique_ptr<gl::HeadlessContext> ctx;
    std::unique_ptr<GpuRenderer> gpu;
};
}  // namespace

TEST_F(GpuRendererTest, AgreesWithTheCpuReferenceOutsideAndInside) {
    auto t = makeScene(k_box, {32, 32, 32}, clumpy, {{{0.05, 0.0, 0.02}, {1.0, 0.9, 0.7}}}, 0.6, 0.6);
    MarchSettings s;
    s.drawStars = false;
    const RenderCamera outside{{0.4, 0.3, 3.0}, glm::dmat3(1.0)};
    const RenderCamera inside{{0.1, -0.2, 0.3}, glm::dmat3(glm::rotate(glm::dmat4(1.0), 0.7, glm::dvec3(0, 1, 0)))};
    const View out = perspectiveView(outside, 60, 40, 30), in = perspectiveView(inside, 60, 40, 30);
    expectAgreement(compare(gpu->render(t->scene, out, s), renderCpu(t->scene, out, s)), "outside");
    expectAgreement(compare(gpu->render(t->scene, in, s), renderCpu(t->scene, in, s)), "inside");
}

TEST_F(GpuRendererTest, ManyStarsEmissionAndMultires) {
    // 10 stars take two passes of 8: superposition must hold across passes.
    std::vector<TestStar> stars;
    for (int i = 0; i < 10; ++i)
        stars.push_back({{0.6 * std::cos(i * 0.7), 0.3 * std::sin(i * 1.3), 0.6 * std::sin(i * 0.7)},
                         {0.2 + 0.05 * i, 0.3, 0.5 - 0.03 * i}});
    auto t = makeScene(k_box, {32, 32, 32}, clumpy, stars, 0.6, 0.6, 3);
    volumes::EmissionGrid emission({16, 16, 16}, k_box, volumes::MemoryBudget::system(), "emission");
    for (int k = 0; k < 16; ++k)
        for (int j = 0; j < 16; ++j)
            for (int i = 0; i < 16; ++i) {
                const glm::dvec3 p = emission.voxelCenter(i, j, k);
                const float e = float(0.05 * std::exp(-glm::dot(p, p) / 0.1));
                emission.at(i, j, k) = glm::vec3(e * 2, e, e * 0.5f);
            }
    t->scene.emission = &emission;
    MarchSettings s;
    s.drawStars = false;
    const View view = perspectiveView({{0.2, 0.1, 3.0}, glm::dmat3(1.0)}, 55, 32, 32);
    expectAgreement(compare(gpu->render(t->scene, view, s), renderCpu(t->scene, view, s)), "10 stars + emission");
    s.multiresLevels = 2;
    expectAgreement(compare(gpu->render(t->scene, view, s), renderCpu(t->scene, view, s)), "multires 2");
}

TEST_F(GpuRendererTest, CubeFacesRenderOnlyTheirRegion) {
    auto t = makeScene(k_box, {32, 32, 32}, clumpy, {{{0, 0, 0}}}, 0.6, 0.6);
    MarchSettings s;
    const RenderCamera cam{{0.1, 0.2, 0.25}, glm::dmat3(1.0)};
    for (image::CubeFace f : {image::CubeFace::PosY, image::CubeFace::NegZ}) {
        View view = cubeFaceView(cam, glm::dmat3(1.0), f, 24);
        view.region = {0, 0, 24, 13};  // the upper half and a margin, as a 180° dome needs
        const image::Image g = gpu->render(t->scene, view, s);
        expectAgreement(compare(g, renderCpu(t->scene, view, s)), image::cubeFaceName(f));
        for (int y = 13; y < 24; ++y)
            for (int x = 0; x < 24; ++x) ASSERT_EQ(g.at(x, y, 1), 0.0f) << "outside the region";
    }
}

TEST_F(GpuRendererTest, UploadsOnlyWhatChanged) {
    auto t = makeScene(k_box, {16, 16, 16}, clumpy, {{{0, 0, 0}}, {{0.3, 0, 0}}}, 0.6, 0.6, 2);
    MarchSettings s;
    s.multiresLevels = 1;
    const View view = perspectiveView({{0, 0, 3}, glm::dmat3(1.0)}, 40, 16, 16);
    gpu->render(t->scene, view, s);
    const GpuRenderStats first = gpu->stats();
    EXPECT_EQ(first.volumeUploads, 2);  // two levels
    EXPECT_EQ(first.depthUploads, 4);   // two stars x two levels
    EXPECT_EQ(first.tableUploads, 1);
    // Camera motion, star colour and luminosity, R_V, albedo and density scale: no uploads.
    t->scene.stars[0].luminosity = {3, 2, 1};
    t->scene.optics.densityScale = 1.7;
    t->scene.optics.albedo = 0.5;
    t->scene.optics.extinctionRatio = {0.8, 1.0, 1.2};
    gpu->render(t->scene, perspectiveView({{0.5, 0, 2.5}, glm::dmat3(1.0)}, 40, 16, 16), s);
    EXPECT_EQ(gpu->stats().volumeUploads, first.volumeUploads);
    EXPECT_EQ(gpu->stats().depthUploads, first.depthUploads);
    EXPECT_EQ(gpu->stats().tableUploads, first.tableUploads);
}

TEST_F(GpuRendererTest, ExtremesStayFiniteOnTheGpu) {
    MarchSettings s;
    s.multiresLevels = 1;
    for (double sigma : {0.0, 8e4}) {
        auto t = makeScene(k_box, {8, 8, 8}, [&](glm::dvec3) { return sigma; }, {{{0, 0, 0}}, {{0.125, 0.125, 0.125}}},
                           0.6, 0.6, 2, 10.0, 2000);
        for (const RenderCamera& cam : {RenderCamera{{0.3, 0.2, 4}, glm::dmat3(1.0)}, RenderCamera{{0.1, 0.1, 0.1}, glm::dmat3(1.0)}}) {
            const image::Image img = gpu->render(t->scene, perspectiveView(cam, 60, 16, 16), s);
            for (float v : img.pixels) ASSERT_TRUE(std::isfinite(v)) << sigma;
        }
    }
}


TEST_F(GpuRendererTest, EmptySpaceSkippingIsExactOnSizesThatAreNotMultiplesOfTheBlock) {
    // 20 voxels per edge: 3 occupancy blocks of 8 cover 24 voxels, the last block hanging over
    // the box. Dust only in one clump; the rest of the box is empty and skipped, which must not
    // change the image (the CPU reference never skips).
    auto t = makeScene(k_box, {20, 20, 20},
                       [](glm::dvec3 p) { return glm::length(p - glm::dvec3(0.6, 0.55, 0.5)) < 0.3 ? 4.0 : 0.0; },
                       {{{0.2, 0.1, 0.3}}}, 0.6, 0.6);
    MarchSettings s;
    s.drawStars = false;
    for (const RenderCamera& cam : {RenderCamera{{0.0, 0.0, 3.0}, glm::dmat3(1.0)},
                                    RenderCamera{{0.5, 0.4, 0.95}, glm::dmat3(1.0)}}) {  // inside the box
        const View view = perspectiveView(cam, 70, 32, 32);
        expectAgreement(compare(gpu->render(t->scene, view, s), renderCpu(t->scene, view, s)), "odd-size skipping");
    }
}

TEST_F(GpuRendererTest, BackgroundAgreesWithTheCpuThroughDustAndMultires) {
    image::Image bg(48, 24, {"R", "G", "B"});
    for (int y = 0; y < 24; ++y)
        for (int x = 0; x < 48; ++x)
            for (std::size_t c = 0; c < 3; ++c) bg.at(x, y, c) = float(0.5 + 0.02 * x + 0.03 * y + 0.1 * double(c));
    auto t = makeScene(k_box, {16, 16, 16}, clumpy, {{{0.1, 0, 0}}, {{-0.3, 0.2, 0.1}}}, 0.6, 0.6, 2);
    t->scene.background = &bg;
    MarchSettings s;
    s.multiresLevels = 1;
    const View view = perspectiveView({{0.2, 0.1, 2.5}, glm::dmat3(1.0)}, 70, 24, 24);
    expectAgreement(compare(gpu->render(t->scene, view, s), renderCpu(t->scene, view, s)), "background");
}
