// The GPU ray-caster against the CPU reference on llvmpipe (OpenColorIO's GPU tests do the same
// with explicit tolerances): outside and inside cameras, one and many stars, emission, multires,
// cube faces, and the extremes.
#include "dustdome/gl/buffer.h"
#include "dustdome/gl/context.h"
#include "dustdome/optics/extinction.h"
#include "dustdome/render/bench.h"
#include "dustdome/render/channel_table.h"
#include "dustdome/render/cpu_renderer.h"
#include "dustdome/render/gpu_renderer.h"
#include "dustdome/render/multiple_scattering.h"

#include "gpu_agreement.h"
#include "test_scenes.h"

#include <gtest/gtest.h>

#include <numbers>
#include <tuple>

#include <glm/gtc/matrix_transform.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <new>
#include <optional>
#include <sstream>

using namespace dustdome;
using namespace dustdome::render;
using namespace dustdome::render::testing;

namespace {
class GpuRendererTest : public ::testing::Test {
protected:
    void SetUp() override {
        ctx = gl::HeadlessContext::create();
        setSoftwareGl(ctx->info().software);
        gpu = std::make_unique<GpuRenderer>();
    }
    std::unique_ptr<gl::HeadlessContext> ctx;
    std::unique_ptr<GpuRenderer> gpu;
};
}  // namespace

namespace {
// A red-tinted Gaussian glow of emission at the box's centre, 16³ (the emission tests' source).
volumes::EmissionGrid centralEmission() {
    volumes::EmissionGrid emission({16, 16, 16}, k_box, volumes::MemoryBudget::system(), "emission");
    for (int k = 0; k < 16; ++k)
        for (int j = 0; j < 16; ++j)
            for (int i = 0; i < 16; ++i) {
                const glm::dvec3 p = emission.voxelCenter(i, j, k);
                const float e = float(0.05 * std::exp(-glm::dot(p, p) / 0.1));
                emission.at(i, j, k) = glm::vec3(e * 2, e, e * 0.5f);
            }
    return emission;
}
}  // namespace

TEST_F(GpuRendererTest, AgreesWithTheCpuReferenceOutsideAndInside) {
    auto t = makeScene(k_box, {32, 32, 32}, clumpy, {{{0.05, 0.0, 0.02}, {1.0, 0.9, 0.7}}}, 0.6, 0.6);
    MarchSettings s;
    s.drawStars = false;
    const RenderCamera outside{{0.4, 0.3, 3.0}, glm::dmat3(1.0)};
    const RenderCamera inside{{0.1, -0.2, 0.3}, glm::dmat3(glm::rotate(glm::dmat4(1.0), 0.7, glm::dvec3(0, 1, 0)))};
    const View out = perspectiveView(outside, 60, 40, 30), in = perspectiveView(inside, 60, 40, 30);
    // Both sources (DESIGN.md "Where the model is evaluated"): the lit volume, and the exact
    // per-sample term (MarchSettings::exactSource), each against its CPU twin.
    for (const bool exact : {false, true}) {
        s.exactSource = exact;
        expectAgreement(gpuAgainstCpu(*gpu, t->scene, out, s), exact ? "outside, exact source" : "outside, lit volume");
        expectAgreement(gpuAgainstCpu(*gpu, t->scene, in, s), exact ? "inside, exact source" : "inside, lit volume");
    }
}

TEST_F(GpuRendererTest, AgreesWithTheExactTableWithinTheTablesStandardErrors) {
    // End to end against the exact per-channel lookups: the GPU's resampled table differs from
    // them by at most c standard errors at every (τ_V, μ) (c: maxErrorInStandardErrors,
    // channel_table.h), and a pixel is a positive sum over samples, linear in the table, so its
    // difference is at most c times the image rendered with the table of standard errors, plus
    // the kernel's float bound. Multires is off: its positive-part differences are not linear.
    auto t = makeScene(k_box, {32, 32, 32}, clumpy, {{{0.05, 0.0, 0.02}, {1.0, 0.9, 0.7}}}, 0.6, 0.6);
    MarchSettings s;
    s.drawStars = false;
    s.multiresLevels = 0;
    const optics::ScatteringTable sigmaTable = standardErrorTable(*t->scene.optics.table);
    RenderScene sigmaScene = t->scene;
    sigmaScene.optics.table = &sigmaTable;
    for (const RenderCamera& cam : {RenderCamera{{0.4, 0.3, 3.0}, glm::dmat3(1.0)}, RenderCamera{{0.1, -0.2, 0.3}, glm::dmat3(1.0)}}) {
        const View view = perspectiveView(cam, 50, 24, 24);
        const image::Image g = gpu->render(t->scene, view, s);
        const image::Image exact = renderCpu(t->scene, view, s), sigma = renderCpu(sigmaScene, view, s);
        const double c = gpu->channelTable()->maxErrorInStandardErrors;
        ASSERT_TRUE(std::isfinite(c));
        double peak = 0.0, worst = 0.0;
        for (float v : exact.pixels) peak = std::max(peak, double(v));
        const double floatBound = worstAgreement() * peak;
        for (std::size_t i = 0; i < exact.pixels.size(); ++i) {
            const double e = std::abs(double(g.pixels[i]) - double(exact.pixels[i]));
            EXPECT_LE(e, floatBound + c * double(sigma.pixels[i])) << i;
            worst = std::max(worst, e / peak);
        }
        ::testing::Test::RecordProperty("worst / peak", std::to_string(worst));
    }
}

TEST_F(GpuRendererTest, ManyStarsEmissionAndMultires) {
    // 10 stars take two passes of 8: superposition must hold across passes.
    std::vector<TestStar> stars;
    for (int i = 0; i < 10; ++i)
        stars.push_back({{0.6 * std::cos(i * 0.7), 0.3 * std::sin(i * 1.3), 0.6 * std::sin(i * 0.7)},
                         {0.2 + 0.05 * i, 0.3, 0.5 - 0.03 * i}});
    auto t = makeScene(k_box, {32, 32, 32}, clumpy, stars, 0.6, 0.6, 3);
    const volumes::EmissionGrid emission = centralEmission();
    t->scene.emission = &emission;
    MarchSettings s;
    s.drawStars = false;
    const View view = perspectiveView({{0.2, 0.1, 3.0}, glm::dmat3(1.0)}, 55, 32, 32);
    expectAgreement(gpuAgainstCpu(*gpu, t->scene, view, s), "10 stars + emission");
    s.multiresLevels = 2;
    expectAgreement(gpuAgainstCpu(*gpu, t->scene, view, s), "multires 2");
}

TEST_F(GpuRendererTest, ObjectSpaceMultipleScatteringAgreesWithTheCpu) {
    // The multiple scattering's moments (multiple_scattering.h) are one grid that both marches
    // sample trilinearly, added in the first pass only: 10 stars (two passes), with and without
    // emission, lit volume and exact source, outside and inside the dust. What is not tested
    // here: the solution's accuracy (accuracy/tests/sphere_test.cpp) and its cost.
    std::vector<TestStar> stars;
    for (int i = 0; i < 10; ++i)
        stars.push_back({{0.6 * std::cos(i * 0.7), 0.3 * std::sin(i * 1.3), 0.6 * std::sin(i * 0.7)},
                         {0.2 + 0.05 * i, 0.3, 0.5 - 0.03 * i}});
    auto t = makeScene(k_box, {32, 32, 32}, [](glm::dvec3 p) { return 20.0 * clumpy(p); }, stars, 0.6, 0.6);
    MultipleScatteringParams mp;
    mp.photons = 40000;
    mp.maxGridEdge = 16;
    const MultipleScattering ms = computeMultipleScattering(t->scene, optics::HenyeyGreenstein(0.6), mp);
    t->scene.multipleScattering = &ms;
    const volumes::EmissionGrid emission = centralEmission();
    MarchSettings s;
    s.drawStars = false;
    const View outside = perspectiveView({{0.2, 0.1, 3.0}, glm::dmat3(1.0)}, 55, 32, 32);
    const View inside = perspectiveView({{0.1, -0.2, 0.3}, glm::dmat3(1.0)}, 70, 32, 32);
    // The source matters: without it the image is darker by more than the bound.
    const image::Image with = gpu->render(t->scene, outside, s);
    RenderScene single = t->scene;
    single.multipleScattering = nullptr;
    const image::Image without = gpu->render(single, outside, s);
    double sumWith = 0, sumWithout = 0;
    for (std::size_t i = 0; i < with.pixels.size(); ++i) sumWith += double(with.pixels[i]), sumWithout += double(without.pixels[i]);
    EXPECT_GT(sumWith, 1.05 * sumWithout) << "the multiple scattering adds light";
    for (const bool withEmission : {false, true}) {
        t->scene.emission = withEmission ? &emission : nullptr;
        for (const bool exact : {false, true}) {
            s.exactSource = exact;
            const std::string what = std::string(withEmission ? "emission, " : "") + (exact ? "exact source" : "lit volume");
            expectAgreement(gpuAgainstCpu(*gpu, t->scene, outside, s), ("outside, " + what).c_str());
            expectAgreement(gpuAgainstCpu(*gpu, t->scene, inside, s), ("inside, " + what).c_str());
        }
    }
}

TEST_F(GpuRendererTest, CubeFacesRenderOnlyTheirRegion) {
    auto t = makeScene(k_box, {32, 32, 32}, clumpy, {{{0, 0, 0}}}, 0.6, 0.6);
    MarchSettings s;
    const RenderCamera cam{{0.1, 0.2, 0.25}, glm::dmat3(1.0)};
    for (image::CubeFace f : {image::CubeFace::PosY, image::CubeFace::NegZ}) {
        View view = cubeFaceView(cam, glm::dmat3(1.0), f, 24);
        view.region = {0, 0, 24, 13};  // the upper half and a margin, as a 180° dome needs
        const image::Image g = gpu->render(t->scene, view, s);
        expectAgreement(compare(g, cpuWithGpuTable(*gpu, t->scene, view, s)), image::cubeFaceName(f));
        for (int y = 13; y < 24; ++y)
            for (int x = 0; x < 24; ++x) ASSERT_EQ(g.at(x, y, 1), 0.0f) << "outside the region";
    }
}

TEST_F(GpuRendererTest, TheCubeFaceWrittenOnTheGpuIsTheRenderedImage) {
    // The frame pipeline's faces (issue 19 item 5): renderIntoCubeFace writes the kept pixels of
    // a face into a cube texture without a read-back, the passes summed and the multires levels
    // combined on the GPU, or, with a background, composited on the CPU and uploaded. Its pixels
    // are render()'s bit for bit (the same floats), and the texture is untouched outside `keep`.
    // Cases: one pass without levels; 10 stars (two passes) with 2 levels, whose combination
    // reaches past the region (the up-sampling's spill, read back by render() as the CPU's
    // combineMultires has it); a background with a level.
    std::vector<TestStar> many;
    for (int i = 0; i < 10; ++i)
        many.push_back({{0.6 * std::cos(i * 0.7), 0.3 * std::sin(i * 1.3), 0.6 * std::sin(i * 0.7)},
                        {0.2 + 0.05 * i, 0.3, 0.5 - 0.03 * i}});
    const image::Image bg = gradientBackground(0.5, 0.02, 0.03);
    struct Case {
        const char* what;
        std::vector<TestStar> stars;
        int levels;
        bool background;
    };
    const Case cases[] = {{"one pass", {{{0.1, 0, 0}}}, 0, false},
                          {"two passes, 2 levels", many, 2, false},
                          {"background, 1 level", {{{0.1, 0, 0}}, {{-0.3, 0.2, 0.1}}}, 1, true}};
    constexpr int k_face = 24;
    const image::PixelRect region{0, 0, k_face, 14}, keep{2, 1, 21, 13};
    for (const Case& c : cases) {
        auto t = makeScene(k_box, {32, 32, 32}, clumpy, c.stars, 0.6, 0.6, 3);
        if (c.background) t->scene.background = &bg;
        MarchSettings s;
        s.drawStars = false;
        s.multiresLevels = c.levels;
        View view = cubeFaceView({{0.1, 0.2, 1.6}, glm::dmat3(1.0)}, glm::dmat3(1.0), image::CubeFace::NegZ, k_face);
        view.region = region;
        const image::Image rendered = gpu->render(t->scene, view, s);
        GLuint id = 0;
        glCreateTextures(GL_TEXTURE_CUBE_MAP, 1, &id);
        const gl::Texture cube(id);
        glTextureStorage2D(id, 1, GL_RGBA32F, k_face, k_face);
        const float marker[4] = {-7.0f, -7.0f, -7.0f, -7.0f};
        glClearTexImage(id, 0, GL_RGBA, GL_FLOAT, marker);
        const int face = int(image::CubeFace::NegZ);
        gpu->renderIntoCubeFace(t->scene, view, s, id, face, keep);
        std::vector<float> texels(std::size_t(k_face) * k_face * 4);
        glGetTextureSubImage(id, 0, 0, 0, face, k_face, k_face, 1, GL_RGBA, GL_FLOAT, GLsizei(texels.size() * sizeof(float)),
                             texels.data());
        ASSERT_EQ(glGetError(), GLenum(GL_NO_ERROR)) << c.what;
        double peak = 0;
        int mismatches = 0, touched = 0;
        for (int y = 0; y < k_face; ++y)
            for (int x = 0; x < k_face; ++x) {
                const float* texel = &texels[(std::size_t(y) * k_face + std::size_t(x)) * 4];
                if (!keep.contains(x, y)) {
                    touched += texel[0] != -7.0f || texel[3] != -7.0f;
                    continue;
                }
                for (std::size_t ch = 0; ch < 3; ++ch) {
                    mismatches += texel[ch] != rendered.at(x, y, ch);
                    peak = std::max(peak, double(rendered.at(x, y, ch)));
                }
                mismatches += texel[3] != 1.0f;
            }
        EXPECT_EQ(mismatches, 0) << c.what;
        EXPECT_EQ(touched, 0) << c.what << ": texels outside the kept pixels written";
        EXPECT_GT(peak, 0.0) << c.what << ": a dark face would pass trivially";
        // The whole face against the CPU reference, the combination's spill below the region
        // included (the row after it is lit by the levels' up-sampling alone).
        const image::Image cpu = cpuWithGpuTable(*gpu, t->scene, view, s);
        expectAgreement(compare(rendered, cpu), c.what);
        if (c.levels > 0) {
            double spill = 0;
            for (int x = 0; x < k_face; ++x) spill += double(rendered.at(x, region.y1, 1));
            EXPECT_GT(spill, 0.0) << c.what << ": no spill, the case tests nothing of it";
        }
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

TEST_F(GpuRendererTest, NewContentAtAReusedAddressIsUploadedAgain) {
    // Issue 17 item 3: the GPU cached its uploads by address, and the scene preparer frees a grid
    // before it allocates the next, so a new grid at a reused address showed the old texture.
    // Here the dust pyramid is destroyed and a denser one built at the same address, a star's
    // depths are assigned anew in place, the emission is rewritten in place (touch()), and a
    // background is changed in place and replaced: each next frame must be what a fresh renderer
    // makes of the new content, pixel for pixel.
    const volumes::MemoryBudget budget = volumes::MemoryBudget::system();
    auto t = makeScene(k_box, {16, 16, 16}, clumpy, {{{0.1, 0, 0}}}, 0.6, 0.6, 2);
    volumes::EmissionGrid emission({8, 8, 8}, k_box, budget, "test emission");
    for (glm::vec3& e : emission.values()) e = glm::vec3(0.02f, 0.01f, 0.005f);
    t->scene.emission = &emission;
    MarchSettings s;
    s.multiresLevels = 1;
    const View view = perspectiveView({{0.2, 0.1, 3.0}, glm::dmat3(1.0)}, 50, 24, 24);
    auto fresh = [&] {
        GpuRenderer other;
        return other.render(t->scene, view, s);
    };
    auto maxDiff = [](const image::Image& a, const image::Image& b) {
        double m = 0;
        for (std::size_t i = 0; i < a.pixels.size(); ++i)
            m = std::max(m, double(std::abs(a.pixels[i] - b.pixels[i])));
        return m;
    };
    const image::Image before = gpu->render(t->scene, view, s);
    ASSERT_EQ(maxDiff(before, fresh()), 0.0);

    // The dust: three times denser, built where the old pyramid was.
    const auto denser = makeScene(k_box, {16, 16, 16}, [](glm::dvec3 p) { return 3.0 * clumpy(p); }, {}, 0.6, 0.6, 2);
    volumes::DustPyramid* at = t->pyramid.get();
    at->~DustPyramid();
    new (at) volumes::DustPyramid(denser->pyramid->level(0), 2, budget);
    ASSERT_EQ(t->scene.dust, at);
    *t->illumination[0] = volumes::StarIllumination(*t->pyramid, {0.1, 0, 0}, budget);
    const image::Image dustChanged = gpu->render(t->scene, view, s);
    EXPECT_GT(maxDiff(dustChanged, before), 1e-3 * maxDiff(before, image::Image(24, 24, {"R", "G", "B"})));
    EXPECT_EQ(maxDiff(dustChanged, fresh()), 0.0) << "the old dust or depths stayed on the GPU";

    // The emission rewritten in place.
    for (glm::vec3& e : emission.values()) e = glm::vec3(0.2f, 0.1f, 0.05f);
    emission.touch();
    const image::Image emissionChanged = gpu->render(t->scene, view, s);
    EXPECT_GT(maxDiff(emissionChanged, dustChanged), 0.0);
    EXPECT_EQ(maxDiff(emissionChanged, fresh()), 0.0) << "the old emission stayed on the GPU";

    // A background (uploaded by its image's generation, issue 19 item 5), then brightened in
    // place (generation.bump()), then replaced at the same address.
    image::Image bg = gradientBackground(0.5, 0.02, 0.03);
    t->scene.background = &bg;
    const image::Image withBackground = gpu->render(t->scene, view, s);
    EXPECT_GT(maxDiff(withBackground, emissionChanged), 0.0);
    EXPECT_EQ(maxDiff(withBackground, fresh()), 0.0);
    for (float& v : bg.pixels) v *= 2.0f;
    bg.generation.bump();
    const image::Image brighter = gpu->render(t->scene, view, s);
    EXPECT_GT(maxDiff(brighter, withBackground), 0.0);
    EXPECT_EQ(maxDiff(brighter, fresh()), 0.0) << "the old background stayed on the GPU";
    bg = gradientBackground(0.1, 0.05, 0.01);
    const image::Image replaced = gpu->render(t->scene, view, s);
    EXPECT_GT(maxDiff(replaced, brighter), 0.0);
    EXPECT_EQ(maxDiff(replaced, fresh()), 0.0) << "the old background stayed on the GPU";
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
        expectAgreement(gpuAgainstCpu(*gpu, t->scene, view, s), "odd-size skipping");
    }
}

TEST_F(GpuRendererTest, BackgroundAgreesWithTheCpuThroughDustAndMultires) {
    const image::Image bg = gradientBackground(0.5, 0.02, 0.03);
    auto t = makeScene(k_box, {16, 16, 16}, clumpy, {{{0.1, 0, 0}}, {{-0.3, 0.2, 0.1}}}, 0.6, 0.6, 2);
    t->scene.background = &bg;
    MarchSettings s;
    s.multiresLevels = 1;
    const View view = perspectiveView({{0.2, 0.1, 2.5}, glm::dmat3(1.0)}, 70, 24, 24);
    expectAgreement(gpuAgainstCpu(*gpu, t->scene, view, s), "background");
}

TEST_F(GpuRendererTest, EveryStarCountVariantAgreesWithTheCpu) {
    // One program per star count (march.comp NUM_STARS): stars 0-2 read their depths with the
    // dust, 3-6 from a second texture, 7 from a third; 9 stars take a second pass of one. Emission
    // with no stars is the NUM_STARS = 0, HAS_EMISSION = 1 variant.
    std::vector<TestStar> all;
    for (int i = 0; i < 9; ++i)
        all.push_back({{0.5 * std::cos(i * 0.9), 0.4 * std::sin(i * 1.7), 0.5 * std::sin(i * 0.9)},
                       {0.3 + 0.07 * i, 0.4, 0.6 - 0.05 * i}});
    MarchSettings s;
    s.drawStars = false;
    const View view = perspectiveView({{0.1, 0.2, 3.0}, glm::dmat3(1.0)}, 50, 16, 16);
    for (std::size_t n = 1; n <= all.size(); ++n) {
        auto t = makeScene(k_box, {16, 16, 16}, clumpy, {all.begin(), all.begin() + std::ptrdiff_t(n)}, 0.6, 0.6);
        for (const bool exact : {false, true}) {  // the lit volume's passes and the exact kernel's
            s.exactSource = exact;
            const std::string what = std::to_string(n) + " stars" + (exact ? ", exact source" : ", lit volume");
            expectAgreement(gpuAgainstCpu(*gpu, t->scene, view, s), what.c_str());
        }
    }
    s.exactSource = false;
    auto t = makeScene(k_box, {16, 16, 16}, clumpy, {}, 0.6, 0.6);
    volumes::EmissionGrid emission({8, 8, 8}, k_box, volumes::MemoryBudget::system(), "emission");
    for (int k = 0; k < 8; ++k)
        for (int j = 0; j < 8; ++j)
            for (int i = 0; i < 8; ++i) emission.at(i, j, k) = glm::vec3(0.1f * float(i), 0.05f * float(j), 0.02f * float(k + 1));
    t->scene.emission = &emission;
    expectAgreement(gpuAgainstCpu(*gpu, t->scene, view, s), "emission, no stars");
}

TEST_F(GpuRendererTest, TheLitVolumeIsBakedOncePerCameraPositionAndWhatItHolds) {
    // Issue 19 item 1: every face and tile of a frame shares one bake; a preview that only turns
    // the camera bakes nothing; a move, a star's change or the dust's bakes again. Stars 0-7 are
    // one pass, the ninth a second.
    std::vector<TestStar> nine;
    for (int i = 0; i < 9; ++i) nine.push_back({{0.4 * std::cos(i * 0.7), 0.3 * std::sin(i * 1.3), 0.2}});
    auto t = makeScene(k_box, {16, 16, 16}, clumpy, nine, 0.6, 0.6, 2);
    MarchSettings s;
    s.drawStars = false;
    s.multiresLevels = 1;  // level 1 marches the exact source: no bake of its own
    const RenderCamera camera{{0.1, 0.2, 3.0}, glm::dmat3(1.0)};
    for (image::CubeFace f : image::k_cubeFaces) gpu->render(t->scene, cubeFaceView(camera, glm::dmat3(1.0), f, 16), s);
    EXPECT_EQ(gpu->stats().litBakes, 2) << "one bake per pass for all six faces";
    const RenderCamera turned{camera.position, glm::dmat3(glm::rotate(glm::dmat4(1.0), 0.4, glm::dvec3(0, 1, 0)))};
    gpu->render(t->scene, perspectiveView(turned, 50, 16, 16), s);
    EXPECT_EQ(gpu->stats().litBakes, 2) << "turning the camera bakes nothing";
    gpu->render(t->scene, perspectiveView({{0.1, 0.2, 2.9}, glm::dmat3(1.0)}, 50, 16, 16), s);
    EXPECT_EQ(gpu->stats().litBakes, 4) << "a moved camera bakes each pass";
    t->scene.stars[8].luminosity = {2.0, 2.0, 2.0};
    gpu->render(t->scene, perspectiveView({{0.1, 0.2, 2.9}, glm::dmat3(1.0)}, 50, 16, 16), s);
    EXPECT_EQ(gpu->stats().litBakes, 5) << "only the changed star's pass";
    s.exactSource = true;
    gpu->render(t->scene, perspectiveView({{0.1, 0.2, 2.5}, glm::dmat3(1.0)}, 50, 16, 16), s);
    EXPECT_EQ(gpu->stats().litBakes, 5) << "the exact source bakes nothing";
    // The first pass's volume holds the object-space multiple scattering (bake.comp), weighted
    // for the march's step: a new solution or step bakes that pass again, nothing else.
    s.exactSource = false;
    const View moved = perspectiveView({{0.1, 0.2, 2.9}, glm::dmat3(1.0)}, 50, 16, 16);
    MultipleScatteringParams mp;
    mp.photons = 4095;
    mp.maxGridEdge = 8;
    const MultipleScattering ms = computeMultipleScattering(t->scene, optics::HenyeyGreenstein(0.6), mp);
    t->scene.multipleScattering = &ms;
    gpu->render(t->scene, moved, s);
    EXPECT_EQ(gpu->stats().litBakes, 6) << "a multiple-scattering solution bakes the first pass";
    gpu->render(t->scene, moved, s);
    EXPECT_EQ(gpu->stats().litBakes, 6) << "the same solution bakes nothing";
    s.stepVoxels = 0.25;  // from the default 0.5
    gpu->render(t->scene, moved, s);
    EXPECT_EQ(gpu->stats().litBakes, 7) << "another step bakes the first pass";
}

TEST_F(GpuRendererTest, TheLitVolumeIsTheExactSourceWithinItsMeasuredError) {
    // Issue 19's error targets, on a generated-looking clumpy shell at 64³ (the error shrinks
    // with the voxel: docs/rendering.md "The lit volume"), one star and five, the camera
    // outside, inside the dust, and close to a star: the lit volume's image against the exact
    // per-sample source's, at most 1% relative RMS and 3% in the worst 8×8 block. Likewise with
    // the object-space multiple scattering (issue 21), which the lit volume holds outside the
    // exact zones (bake.comp) and the exact program adds per sample inside them, once: the whole
    // image, and the multiply scattered light alone (the image with it less the image without).
    const std::vector<TestStar> five = {{{0, 0, 0}}, {{0.3, 0.1, 0.1}}, {{-0.25, -0.1, 0.2}},
                                        {{0.1, -0.3, -0.15}}, {{-0.1, 0.25, -0.2}}};
    MarchSettings s;
    s.drawStars = false;
    s.stepVoxels = 1.0;  // the draft preset's
    auto minus = [](image::Image a, const image::Image& b) {
        for (std::size_t i = 0; i < a.pixels.size(); ++i) a.pixels[i] -= b.pixels[i];
        return a;
    };
    for (const std::size_t stars : {std::size_t(1), std::size_t(5)}) {
        auto t = makeScene(k_box, {64, 64, 64}, clumpy, {five.begin(), five.begin() + std::ptrdiff_t(stars)}, 0.6, 0.6);
        MultipleScatteringParams mp;
        mp.photons = 40000;
        mp.maxGridEdge = 16;
        const MultipleScattering ms = computeMultipleScattering(t->scene, optics::HenyeyGreenstein(0.6), mp);
        RenderScene withMultiple = t->scene;
        withMultiple.multipleScattering = &ms;
        for (const RenderCamera& cam :
             {RenderCamera{{0.4, 0.3, 3.0}, glm::dmat3(1.0)},
              RenderCamera{{0.15, -0.1, 0.75}, glm::dmat3(glm::rotate(glm::dmat4(1.0), 0.3, glm::dvec3(0, 1, 0)))},
              RenderCamera{{0.05, 0.05, 0.35}, glm::dmat3(1.0)}}) {
            const View view = perspectiveView(cam, 60, 64, 64);
            auto render = [&](const RenderScene& scene, bool exact) {
                s.exactSource = exact;
                return gpu->render(scene, view, s);
            };
            const image::Image lit = render(t->scene, false), exact = render(t->scene, true);
            const image::Image litAll = render(withMultiple, false), exactAll = render(withMultiple, true);
            std::ostringstream where;
            where << stars << " stars from " << cam.position.x << ", " << cam.position.y << ", " << cam.position.z;
            for (const auto& [what, e] : {std::pair{"single", imageError(lit, exact)},
                                          std::pair{"with multiple scattering", imageError(litAll, exactAll)},
                                          std::pair{"multiple scattering alone",
                                                    imageError(minus(litAll, lit), minus(exactAll, exact))}}) {
                const std::string name = where.str() + ", " + what;
                ::testing::Test::RecordProperty(name + " rms", std::to_string(e.rms));
                ::testing::Test::RecordProperty(name + " worst block", std::to_string(e.worstBlock));
                std::printf("%s: rms %.4f, worst block %.4f\n", name.c_str(), e.rms, e.worstBlock);
                EXPECT_LE(e.rms, 0.01) << name;
                EXPECT_LE(e.worstBlock, 0.03) << name;
            }
        }
    }
}

TEST_F(GpuRendererTest, TheExactZonesAddTheMultipleScatteringOnce) {
    // The exact program beside a lit volume takes the multiply scattered light from the moments
    // at every sample (march.comp's HAS_MULTIPLE 1), the lit program from the lit volume. The
    // multiply scattered light alone (the image with it less the image without) is the exact
    // source's within the lit volume's targets (1% RMS, 3% in the worst 8×8 block, as above):
    // counted twice it would be 100% too bright, missing 100% too dark. Inside the dust with the
    // default zones (the camera zone's 8 voxels from the moments, the rest from the lit volume),
    // and from outside with star zones so large that every ray is the exact program's and the
    // camera zone holds no dust (all of it from the moments beside a lit volume).
    auto t = makeScene(k_box, {64, 64, 64}, clumpy, {{{0, 0, 0}}, {{0.3, 0.1, 0.1}}}, 0.6, 0.6);
    MultipleScatteringParams mp;
    mp.photons = 40000;
    mp.maxGridEdge = 16;
    const MultipleScattering ms = computeMultipleScattering(t->scene, optics::HenyeyGreenstein(0.6), mp);
    RenderScene withMultiple = t->scene;
    withMultiple.multipleScattering = &ms;
    MarchSettings s;
    s.drawStars = false;
    s.stepVoxels = 1.0;
    auto alone = [&](const View& view, const MarchSettings& settings) {
        image::Image a = gpu->render(withMultiple, view, settings);
        const image::Image b = gpu->render(t->scene, view, settings);
        for (std::size_t i = 0; i < a.pixels.size(); ++i) a.pixels[i] -= b.pixels[i];
        return a;
    };
    struct Case {
        const char* what;
        RenderCamera camera;
        std::optional<double> starZoneVoxels;  // none: the default
    };
    for (const Case& c : {Case{"inside, default zones", {{0.15, -0.1, 0.75}, glm::dmat3(1.0)}, std::nullopt},
                          Case{"outside, default zones", {{0.4, 0.3, 3.0}, glm::dmat3(1.0)}, std::nullopt},
                          Case{"outside, every ray in a star zone", {{0.4, 0.3, 3.0}, glm::dmat3(1.0)}, 1000.0}}) {
        const View view = perspectiveView(c.camera, 60, 48, 48);
        s.exactSource = true;
        const image::Image reference = alone(view, s);
        s.exactSource = false;
        s.litStarZoneVoxels = c.starZoneVoxels;
        const ImageError e = imageError(alone(view, s), reference);
        std::printf("multiple scattering alone, %s: rms %.4f, worst block %.4f\n", c.what, e.rms, e.worstBlock);
        EXPECT_LE(e.rms, 0.01) << c.what;
        EXPECT_LE(e.worstBlock, 0.03) << c.what;
        // The same path on the CPU.
        expectAgreement(gpuAgainstCpu(*gpu, withMultiple, view, s), c.what);
    }
}

TEST_F(GpuRendererTest, PerChannelTableIsRecomputedOnlyWhenTableOrExtinctionRatiosChange) {
    auto t = makeScene(k_box, {16, 16, 16}, clumpy, {{{0, 0, 0}}}, 0.6, 0.6);
    MarchSettings s;
    s.drawStars = false;
    const View view = perspectiveView({{0, 0, 3}, glm::dmat3(1.0)}, 40, 16, 16);
    gpu->render(t->scene, view, s);
    EXPECT_EQ(gpu->stats().tableResamples, 1);
    t->scene.optics.albedo = 0.5;  // a uniform: the table stays
    gpu->render(t->scene, view, s);
    EXPECT_EQ(gpu->stats().tableResamples, 1);
    // A new R_V: the per-channel table T_c(τ_V, μ) = S(k_c τ_V, μ) follows, and still agrees.
    t->scene.optics.extinctionRatio = optics::channelExtinctionRatios(5.0);
    expectAgreement(gpuAgainstCpu(*gpu, t->scene, view, s), "R_V = 5");
    EXPECT_EQ(gpu->stats().tableResamples, 2);
    EXPECT_EQ(gpu->stats().tableUploads, 1);
}

TEST_F(GpuRendererTest, ExtremesAgreeWithTheCpuAndStayFinite) {
    // Issue 6 item 10 on the GPU: per-voxel τ from 0 to 2e4, albedo 0 and 1, g near ±1, stars
    // inside a dense voxel, outside and inside cameras. Where the reference has light, the GPU must
    // agree with it as on ordinary scenes.
    MarchSettings s;
    s.multiresLevels = 1;
    s.drawStars = false;
    struct Case {
        double sigmaPerPc, albedo, g;
        bool denseBall;  // σ only within 0.2 pc of the centre (two stars inside), 0.5/pc elsewhere
    };
    for (const Case c : {Case{0.0, 0.6, 0.6, false}, Case{8e4, 0.6, 0.6, false}, Case{8e4, 0.6, 0.6, true},
                         Case{8.0, 0.0, 0.6, false}, Case{8.0, 1.0, 0.6, false}, Case{8.0, 0.6, 0.999, false},
                         Case{8.0, 0.6, -0.999, false}, Case{0.4, 1.0, 0.999, false}}) {
        // 8 voxels over 2 pc: per-voxel τ = σ / 4; 8e4 gives 2e4.
        auto t = makeScene(k_box, {8, 8, 8},
                           [&](glm::dvec3 p) { return !c.denseBall || glm::length(p) < 0.2 ? c.sigmaPerPc : 0.5; },
                           {{{0.0, 0.0, 0.0}}, {{0.125, 0.125, 0.125}}, {{0.6, 0.3, -0.2}}}, c.albedo, c.g, 2, 10.0, 2000);
        for (const RenderCamera& cam : {RenderCamera{{0.3, 0.2, 4}, glm::dmat3(1.0)}, RenderCamera{{0.1, 0.1, 0.5}, glm::dmat3(1.0)}}) {
            const View view = perspectiveView(cam, 60, 16, 16);
            const image::Image g = gpu->render(t->scene, view, s), r = cpuWithGpuTable(*gpu, t->scene, view, s);
            std::ostringstream what;
            what << "sigma " << c.sigmaPerPc << " albedo " << c.albedo << " g " << c.g << " ball " << c.denseBall;
            for (float v : g.pixels) ASSERT_TRUE(std::isfinite(v)) << what.str();
            if (c.sigmaPerPc == 0.0 || c.albedo == 0.0 || (c.sigmaPerPc > 1e4 && !c.denseBall)) {
                // No light: an empty box, black dust, or every star buried in opaque dust
                // (exp(-2e4) underflows to exactly zero on both paths).
                for (std::size_t i = 0; i < g.pixels.size(); ++i) {
                    EXPECT_EQ(g.pixels[i], 0.0f) << what.str();
                    EXPECT_EQ(r.pixels[i], 0.0f) << what.str();
                }
            } else {
                // g = 0.999: the table resolves the forward peak, about 1 − g = 1e-3 rad wide
                // (optics::forwardPeakGrid), where ln p changes by up to 3√g / (2(1 − g)) ≈ 1500
                // per rad (HG's largest log-slope, at θ = (1 − g)/√g). The GPU's scattering angle
                // comes from float positions relative to the camera, whose last bit is 2^-24 |x|:
                // about 2^-24 · 4 pc / 0.5 pc ≈ 5e-7 rad for a sample 0.5 pc from a star seen
                // from 4 pc, so the light of the peak's samples moves by up to 7e-4 between the
                // GPU and the CPU's double (measured: 1.4e-4 mean, thin dust at a = 1). The
                // bound adds that; every other case is ordinary (the peak is binned backward,
                // and below g ≈ 0.77 its clamp is 4°).
                const double floatPeak =
                    c.g > 0.77 ? 3.0 * std::sqrt(c.g) / (2.0 * (1.0 - c.g)) * std::ldexp(glm::length(cam.position), -24) / 0.5
                               : 0.0;
                expectAgreement(compare(g, r), what.str().c_str(), floatPeak);
            }
        }
    }
}

TEST_F(GpuRendererTest, DegenerateVolumesAndGrazingRays) {
    // A volume one voxel thick seen face-on and edge-on, and rays exactly along the box's faces
    // (a camera in the plane of the top face: the middle row of an odd-height image has d.y = 0).
    MarchSettings s;
    s.drawStars = false;
    auto thin = makeScene({{-1, -1, 0}, {2, 2, 0.01}}, {8, 8, 1}, [](glm::dvec3) { return 50.0; }, {{{0, 0, 0.5}}}, 0.6, 0.6, 2);
    for (const RenderCamera& cam : {RenderCamera{{0.1, 0.05, 3}, glm::dmat3(1.0)},
                                    RenderCamera{{0.1, 0.2, 0.005}, glm::dmat3(1.0)}}) {  // inside the slab
        const View view = perspectiveView(cam, 90, 16, 16);
        const image::Image g = gpu->render(thin->scene, view, s);
        for (float v : g.pixels) ASSERT_TRUE(std::isfinite(v));
        expectAgreement(compare(g, cpuWithGpuTable(*gpu, thin->scene, view, s)), "one voxel thick");
    }
    auto t = makeScene(k_box, {16, 16, 16}, clumpy, {{{0.1, 0, 0}}}, 0.6, 0.6);
    for (const RenderCamera& cam : {RenderCamera{{0.2, 1.0, 4}, glm::dmat3(1.0)},     // top face's plane
                                    RenderCamera{{1.0, 0.3, 4}, glm::dmat3(1.0)}}) {  // a side face's plane
        const View view = perspectiveView(cam, 40, 15, 15);
        const image::Image g = gpu->render(t->scene, view, s);
        for (float v : g.pixels) ASSERT_TRUE(std::isfinite(v));
        expectAgreement(compare(g, cpuWithGpuTable(*gpu, t->scene, view, s)), "grazing");
    }
    // An empty volume: no light at all but the stars' own images.
    auto empty = makeScene(k_box, {8, 8, 8}, [](glm::dvec3) { return 0.0; }, {{{0, 0, 0}}}, 0.6, 0.6);
    const image::Image e = gpu->render(empty->scene, perspectiveView({{0.3, 0.1, 0.2}, glm::dmat3(1.0)}, 90, 16, 16), s);
    for (float v : e.pixels) ASSERT_EQ(v, 0.0f);
}

namespace {
double total(const image::Image& img) {
    double s = 0;
    for (float v : img.pixels) s += double(v);
    return s;
}
double channel(const image::Image& img, std::size_t c) {
    double s = 0;
    for (int y = 0; y < img.height; ++y)
        for (int x = 0; x < img.width; ++x) s += double(img.at(x, y, c));
    return s;
}
std::function<double(glm::dvec3)> slab(double z0, double z1, double sigma) {
    return [=](glm::dvec3 p) { return p.z > z0 && p.z < z1 ? sigma : 0.0; };
}
}  // namespace

TEST_F(GpuRendererTest, PaperQualitativeResultsHoldOnTheGpu) {
    // The qualitative results of cpu_renderer_test.cpp, on GPU images: a white star at the centre,
    // the camera 8 pc away on the axis, a 4° field around the star.
    MarchSettings s;
    s.drawStars = false;
    const View view = perspectiveView({{0, 0, 8}, glm::dmat3(1.0)}, 4, 12, 12);
    auto thinFront = makeScene(k_box, {32, 32, 32}, slab(0.5, 0.75, 0.05), {{{0, 0, 0}}}, 0.6, 0.6);
    auto thinBack = makeScene(k_box, {32, 32, 32}, slab(-0.75, -0.5, 0.05), {{{0, 0, 0}}}, 0.6, 0.6);
    auto denseBack = makeScene(k_box, {32, 32, 32}, slab(-1, -0.5, 300.0), {{{0, 0, 0}}}, 0.6, 0.6);
    const image::Image front = gpu->render(thinFront->scene, view, s), back = gpu->render(thinBack->scene, view, s);
    // Paper 000 section 4.1: forward scattering (HG g = 0.6: p(1)/p(-1) = 64).
    EXPECT_GT(total(front), 5.0 * total(back));
    // Fig. 5: thin veils are bluer than the star (k_B/k_R ≈ 1.77 at R_V = 3.1) ...
    EXPECT_GT(channel(front, 2) / channel(front, 0), 1.5);
    EXPECT_GT(channel(back, 2) / channel(back, 0), 1.5);
    // ... dense dust behind it reflects the star's colour ...
    const image::Image dense = gpu->render(denseBack->scene, view, s);
    EXPECT_GT(channel(dense, 2) / channel(dense, 0), 0.8);
    EXPECT_LT(channel(dense, 2) / channel(dense, 0), 1.25);
    // ... and dense dust in front reddens and dims what lies behind: a white background seen
    // through V-band depth 2 (τ_opt = 2 / a) keeps exp(-k_c 2 / 0.6) per channel.
    image::Image white(16, 8, {"R", "G", "B"});
    std::fill(white.pixels.begin(), white.pixels.end(), 1.0f);
    auto denseFront = makeScene(k_box, {32, 32, 32}, slab(0.25, 0.75, 4.0), {}, 0.6, 0.6);
    denseFront->scene.background = &white;
    const image::Image through = gpu->render(denseFront->scene, view, s);
    const optics::Rgb k = denseFront->scene.optics.extinctionRatio;
    const double n = 144;
    EXPECT_NEAR(channel(through, 1) / n, std::exp(-k.g * 2.0 / 0.6), 0.02 * std::exp(-k.g * 2.0 / 0.6));
    EXPECT_LT(channel(through, 2), channel(through, 1));
    EXPECT_LT(channel(through, 1), channel(through, 0));
}

TEST_F(GpuRendererTest, EachMultiresLevelOnlyBrightensAndMostInFrontOnTheGpu) {
    // Paper 000 Figs. 7 and 9 (the CPU test's geometry): every added level only brightens, and a
    // layer in front of the star gains more than the same layer behind it.
    const View view = perspectiveView({{0, 0, 12}, glm::dmat3(1.0)}, 30, 24, 24);
    const volumes::Box box{{-4, -4, -4}, {8, 8, 8}};
    auto front = makeScene(box, {64, 64, 64}, slab(2.0, 3.0, 0.2), {{{0, 0, 0}}}, 0.6, 0.6, 4);
    auto back = makeScene(box, {64, 64, 64}, slab(-3.0, -2.0, 0.2), {{{0, 0, 0}}}, 0.6, 0.6, 4);
    MarchSettings s;
    s.drawStars = false;
    double gain[2] = {0, 0}, base[2] = {0, 0};
    int which = 0;
    for (const TestScene* t : {front.get(), back.get()}) {
        image::Image last;
        for (int levels = 0; levels <= 3; ++levels) {
            s.multiresLevels = levels;
            const image::Image img = gpu->render(t->scene, view, s);
            if (levels > 0) {
                for (std::size_t i = 0; i < img.pixels.size(); ++i) {
                    ASSERT_GE(img.pixels[i], last.pixels[i]) << "levels " << levels << " pixel " << i;
                }
            }
            if (levels == 0) base[which] = total(img);
            last = img;
        }
        gain[which] = total(last) / base[which] - 1.0;
        ++which;
    }
    EXPECT_GT(gain[0], 0.05) << "a visible brightening in front of the star";
    EXPECT_GT(gain[0], gain[1]);
    EXPECT_GT(gain[0] * base[0], 5.0 * gain[1] * base[1]);
}

TEST_F(GpuRendererTest, CameraPassingThroughAStar) {
    // Issue 6 item 3: the camera at a star, and just beside it, inside the dust: finite images that
    // agree with the reference, and a finite drawn star (distance floored at
    // MarchSettings::minStarDistance). Every ray from a camera at the star passes it at b = 0: the
    // march's line integral of 1/r² (march_shared.glsl starStepSubsamples) floors b at
    // k_starMinImpact R, so the image is finite though bright (it was the voxel sphere's mean
    // 3/R² over the first R until issue 21; the star's light is now integrated along each step,
    // which diverges as a ray's b goes to 0).
    auto t = makeScene(k_box, {16, 16, 16}, clumpy, {{{0.1, 0.05, 0.2}}, {{-0.4, 0.1, 0.0}}}, 0.6, 0.6);
    MarchSettings s;
    for (const glm::dvec3& p : {glm::dvec3(0.1, 0.05, 0.2), glm::dvec3(0.1, 0.05, 0.2 + 1e-4)}) {
        const View view = perspectiveView({p, glm::dmat3(1.0)}, 90, 16, 16);
        s.drawStars = false;
        expectAgreement(gpuAgainstCpu(*gpu, t->scene, view, s), "at a star");
        s.drawStars = true;
        for (float v : gpu->render(t->scene, view, s).pixels) ASSERT_TRUE(std::isfinite(v));
    }
}

TEST_F(GpuRendererTest, TheStarsOwnVoxelIsExactSingleScatteringOnTheGpu) {
    // Issue 21: CpuRenderer.ARayThroughTheStarsOwnVoxelIsExactSingleScattering on the GPU, a
    // close-up of the star (1.5° across from 3 pc: 0.17 voxel spheres per pixel) so that about 110
    // pixels' rays pass it inside its voxel sphere, each against exact single scattering at its
    // own b, for both sources (the star's exact zone marches the lit volume's rays near it with the
    // exact term), and the frame against the CPU twin (the sub-samples' μ in float: 1 − μ without
    // cancellation, starSubsampleMu). 2%: the CPU test's.
    const double R = 0.9, sigma = 0.01 / R, a = 0.6, g = 0.6;
    const RenderCamera camera{{0.0013, 0.0021, 3}, glm::dmat3(1.0)};  // the star off the pixel grid
    const View view = perspectiveView(camera, 1.5, 24, 24);
    auto t = makeScene(k_box, {64, 64, 64}, [=](glm::dvec3 x) { return glm::length(x) < R ? sigma : 0.0; },
                       {{{0, 0, 0}}}, a, g, 1, 0.1, 400000);
    const double voxelSphere = optics::k_voxelSphereRadius * t->scene.dust->level(0).voxelLength();
    for (const double stepVoxels : {1.0, 0.25}) {
        MarchSettings s;
        s.drawStars = false;
        s.stepVoxels = stepVoxels;
        for (const bool exact : {false, true}) {
            s.exactSource = exact;
            expectAgreement(gpuAgainstCpu(*gpu, t->scene, view, s), exact ? "star's voxel, exact" : "star's voxel, lit");
            const image::Image img = gpu->render(t->scene, view, s);
            int inside = 0;
            double worst = 0.0;
            forEachPixelImpact(view, camera, [&](int x, int y, double b) {
                    if (b > 3.0 * voxelSphere) return;
                    const auto ref = thinSphereSingleScattering(R, sigma, b, a, g, t->scene.optics.extinctionRatio);
                    for (int c = 0; c < 3; ++c) {
                        const double ratio = double(img.at(x, y, std::size_t(c))) / ref[std::size_t(c)];
                        worst = std::max(worst, std::abs(ratio - 1.0));
                        EXPECT_NEAR(ratio, 1.0, 0.02) << "b/R_v " << b / voxelSphere << " pixel " << x << ", " << y
                                                      << " channel " << c << (exact ? " exact" : " lit");
                    }
                    if (b < voxelSphere) ++inside;
                });
            EXPECT_GT(inside, 90);
            std::printf("GPU step %.2f %s: %d pixels within R_v, worst |renderer/exact - 1| within 3 R_v = %.4f\n",
                        stepVoxels, exact ? "exact" : "lit", inside, worst);
        }
    }
}

TEST_F(GpuRendererTest, ForwardPeakedPhaseFunctionsMatchExactSingleScatteringOnTheGpu) {
    // Issue 21 item 4 on the GPU, whose table fetch (star_light.glsl) maps μ to the table through
    // the same optics/table_mu.glsl as the CPU: the thin sphere of
    // CpuRenderer.ForwardPeakedPhaseFunctionsMatchExactSingleScatteringInAThinSphere seen whole from
    // outside, every pixel whose ray passes the star at 0.1 ≤ b/R ≤ 0.9 against the exact value
    // at its own b (by symmetry only b matters), for both sources (the lit volume and the exact
    // per-sample term), and the frame against the CPU twin. Tolerances as the CPU test's (issue 21:
    // 5% up to g = 0.95, 20% above); the lit volume's interpolation error is measured below 1%
    // (docs/rendering.md "The lit volume").
    const double R = 0.9, sigma = 0.01 / R, a = 0.6;
    const RenderCamera camera{{0, 0, 3}, glm::dmat3(1.0)};
    const View view = perspectiveView(camera, 40, 24, 24);
    for (const double g : {0.6, 0.95, 0.999}) {
        auto t = makeScene(k_box, {64, 64, 64}, [=](glm::dvec3 x) { return glm::length(x) < R ? sigma : 0.0; },
                           {{{0, 0, 0}}}, a, g, 1, 0.1, 400000);
        const double tolerance = g <= 0.95 ? 0.05 : 0.20;
        MarchSettings s;
        s.drawStars = false;
        s.stepVoxels = 0.25;
        for (const bool exact : {false, true}) {
            s.exactSource = exact;
            expectAgreement(gpuAgainstCpu(*gpu, t->scene, view, s), exact ? "thin sphere, exact" : "thin sphere, lit");
            const image::Image img = gpu->render(t->scene, view, s);
            int checked = 0;
            double worst = 0.0;
            forEachPixelImpact(view, camera, [&](int x, int y, double b) {
                    if (b < 0.1 * R || b > 0.9 * R) return;
                    const auto ref = thinSphereSingleScattering(R, sigma, b, a, g, t->scene.optics.extinctionRatio);
                    for (int c = 0; c < 3; ++c) {
                        const double ratio = double(img.at(x, y, std::size_t(c))) / ref[std::size_t(c)];
                        worst = std::max(worst, std::abs(ratio - 1.0));
                        EXPECT_NEAR(ratio, 1.0, tolerance) << "g " << g << " b/R " << b / R << " pixel " << x << ", " << y
                                                           << " channel " << c << (exact ? " exact" : " lit");
                    }
                    ++checked;
                });
            EXPECT_GT(checked, 100);
            std::printf("GPU g = %.3f %s: %d pixels, worst |renderer/exact - 1| = %.4f\n", g, exact ? "exact" : "lit",
                        checked, worst);
        }
    }
}

namespace {
// The image's error against a reference, in luminance-free terms (every channel), split by scale:
// the 4x4-block means of the error (the structure a fixed step draws, arcs and streaks, which
// survives averaging over neighbouring pixels) and the whole error, each as an RMS relative to
// the reference's (sqrt(Σe²/Σr²)).
struct ScaleSplitError {
    double blocks = 0.0, total = 0.0;
};
ScaleSplitError scaleSplitError(const image::Image& img, const image::Image& ref, int block) {
    double e2 = 0.0, r2 = 0.0, b2 = 0.0, rb2 = 0.0;
    const int nc = int(ref.channels.size());
    for (int by = 0; by + block <= ref.height; by += block)
        for (int bx = 0; bx + block <= ref.width; bx += block)
            for (int c = 0; c < nc; ++c) {
                double e = 0.0, r = 0.0;
                for (int y = by; y < by + block; ++y)
                    for (int x = bx; x < bx + block; ++x) {
                        const double d = double(img.at(x, y, std::size_t(c))) - double(ref.at(x, y, std::size_t(c)));
                        e += d;
                        r += double(ref.at(x, y, std::size_t(c)));
                        e2 += d * d;
                        r2 += double(ref.at(x, y, std::size_t(c))) * double(ref.at(x, y, std::size_t(c)));
                    }
                b2 += e * e;
                rb2 += r * r;
            }
    return {std::sqrt(b2 / rb2), std::sqrt(e2 / r2)};
}
}  // namespace

TEST_F(GpuRendererTest, TheJitterIsFixedPerPixelAndTurnsTheStepsStructureIntoNoise) {
    // Issue 19 item 6 (MarchSettings::jitter, march_shared.glsl rayJitter): at the draft step the
    // fixed step's error is alike in neighbouring pixels (arcs, streaks); shifting each pixel's
    // steps by a fixed fraction turns it into noise. Clumpy dust, a star, the camera inside.
    auto t = makeScene(k_box, {32, 32, 32}, clumpy, {{{0.05, 0.0, 0.02}, {1.0, 0.9, 0.7}}}, 0.6, 0.6);
    const RenderCamera inside{{0.1, -0.2, 0.3}, glm::dmat3(glm::rotate(glm::dmat4(1.0), 0.7, glm::dvec3(0, 1, 0)))};
    const RenderCamera outside{{0.4, 0.3, 3.0}, glm::dmat3(1.0)};
    for (const RenderCamera& cam : {inside, outside}) {
        const View view = perspectiveView(cam, 60, 64, 64);
        MarchSettings s;
        s.drawStars = false;
        s.stepVoxels = 1.0;  // the draft step
        const image::Image jittered = gpu->render(t->scene, view, s);
        // Fixed per pixel: the same frame again is the same image, bit for bit (a still camera's
        // frames do not shimmer).
        EXPECT_EQ(gpu->render(t->scene, view, s).pixels, jittered.pixels);
        s.jitter = false;
        const image::Image midpoints = gpu->render(t->scene, view, s);
        EXPECT_NE(midpoints.pixels, jittered.pixels);
        MarchSettings fine = s;
        fine.stepVoxels = 0.125;
        fine.minTransmittance = 1e-7;
        const image::Image ref = renderCpu(t->scene, view, fine);
        const ScaleSplitError j = scaleSplitError(jittered, ref, 4), m = scaleSplitError(midpoints, ref, 4);
        RecordProperty(cam.position.z > 1.0 ? "outside" : "inside",
                       "block error " + std::to_string(m.blocks) + " -> " + std::to_string(j.blocks) +
                           ", pixel error " + std::to_string(m.total) + " -> " + std::to_string(j.total));
        // The jitter adds no structure: what its 4x4-block means hold beyond the midpoints' is at
        // most its own noise averaged over a block's 16 pixels, total²/16 (noise independent between
        // pixels; the R2 dither's is anticorrelated, so less). Measured: inside 2.55% -> 2.51%
        // (pixel error 2.85% -> 5.81%: the step's error made noise), outside 0.331% -> 0.343%
        // (0.691% -> 0.587%).
        EXPECT_LE(j.blocks * j.blocks, m.blocks * m.blocks + j.total * j.total / 16.0)
            << "block error " << m.blocks << " -> " << j.blocks << ", pixel error " << m.total << " -> " << j.total;
    }
}
