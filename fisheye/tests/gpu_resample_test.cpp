// The GPU resampler against the CPU reference (resample.cpp), on llvmpipe in CI, with explicit
// tolerances (STYLE.md; OpenColorIO's GPU tests do the same), including NaN and Inf texels.
#include "dustdome/fisheye/gpu_resample.h"
#include "dustdome/fisheye/resample.h"
#include "dustdome/gl/context.h"

#include "test_cubes.h"

#include <gtest/gtest.h>

#include <glm/geometric.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

using namespace dustdome;
using namespace dustdome::fisheye;

namespace {
using dustdome::fisheye::testing::cubeOf;

// The largest difference between neighbouring texels of a face (finite ones only).
double largestTexelStep(const CubeMap& cube) {
    double step = 0;
    for (const auto& face : cube.faces)
        for (int y = 0; y < cube.size; ++y)
            for (int x = 0; x < cube.size; ++x)
                for (std::size_t c = 0; c < 3; ++c) {
                    const double v = face.at(x, y, c);
                    if (!std::isfinite(v)) continue;
                    if (x + 1 < cube.size && std::isfinite(face.at(x + 1, y, c)))
                        step = std::max(step, std::abs(double(face.at(x + 1, y, c)) - v));
                    if (y + 1 < cube.size && std::isfinite(face.at(x, y + 1, c)))
                        step = std::max(step, std::abs(double(face.at(x, y + 1, c)) - v));
                }
    return step;
}

struct PixelClass {
    bool nearRim = false;     // a sample within 1e-3 px of the circle's edge
    bool nearCorner = false;  // a sample within half a texel of a cube corner in both s and t
};

PixelClass classify(const DomemasterSpec& spec, int n, int faceSize, int x, int y) {
    PixelClass k;
    for (int b = 0; b < n; ++b)
        for (int a = 0; a < n; ++a) {
            const glm::dvec2 p(x + (a + 0.5) / n, y + (b + 0.5) / n);
            if (std::abs(glm::length(p - glm::dvec2(0.5 * spec.size)) - 0.5 * spec.size) < 1e-3)
                k.nearRim = true;
            const auto d = imageToDome(spec, p);
            if (!d) continue;
            const FacePoint fp = directionToFace(*d);
            const double ds = std::min(fp.st.x, 1 - fp.st.x) * faceSize;
            const double dt = std::min(fp.st.y, 1 - fp.st.y) * faceSize;
            if (ds < 0.5 && dt < 0.5) k.nearCorner = true;
        }
    return k;
}

struct Comparison {
    double worst = 0, worstCorner = 0, worstAlpha = 0;
    int rimSkipped = 0, nonFinite = 0;
};

// Compares GPU and CPU domemasters of a cube with the tolerances of the numerics:
//  - colour: the texture unit may quantize the bilinear sample position to 8 fractional bits
//    (D3D11_SUBTEXEL_FRACTIONAL_BIT_COUNT = 8, the precision NVIDIA hardware has; llvmpipe
//    filters float textures in float), so a lookup may differ from the exact one by up to 2^-8
//    of the largest texel step; float arithmetic for the direction (relative 1e-7, a millionth
//    of a texel) and the sums adds a few 1e-7 on values of order 1: 4e-6.
//  - at cube corners GL recommends averaging the three texels that meet there but lets
//    implementations build the missing fourth texel otherwise (GL 4.5 core §8.13.1); the CPU
//    takes one of the three: they differ by at most two texel steps.
//  - alpha: float against double smoothstep of the feather; the distance to the centre carries
//    a float error of size·6e-8 px, times the smoothstep's slope 1.5/feather: below 2e-5.
//  - pixels with a sample within 1e-3 px of the rim are skipped: float and double may place that
//    sample on different sides of the circle (an alpha step of 1/n²). They must be rare.
Comparison compare(const CubeMap& cube, const DomemasterSpec& spec, int n, const image::Image& gpu,
                   const image::Image& cpu) {
    Comparison r;
    for (int y = 0; y < spec.size; ++y)
        for (int x = 0; x < spec.size; ++x) {
            for (std::size_t c = 0; c < 4; ++c)
                if (!std::isfinite(gpu.at(x, y, c))) ++r.nonFinite;
            const PixelClass k = classify(spec, n, cube.size, x, y);
            if (k.nearRim) {
                ++r.rimSkipped;
                continue;
            }
            double err = 0;
            for (std::size_t c = 0; c < 3; ++c)
                err = std::max(err, double(std::abs(gpu.at(x, y, c) - cpu.at(x, y, c))));
            (k.nearCorner ? r.worstCorner : r.worst) =
                std::max(k.nearCorner ? r.worstCorner : r.worst, err);
            r.worstAlpha =
                std::max(r.worstAlpha, double(std::abs(gpu.at(x, y, 3) - cpu.at(x, y, 3))));
        }
    return r;
}

void expectAgreement(const CubeMap& cube, const DomemasterSpec& spec, int n, const char* what) {
    const GpuResampler gpuResampler;
    const gl::Texture tex = uploadCubeMap(cube);
    const image::Image gpu = gpuResampler.resample(tex.id(), spec, {.supersample = n});
    const image::Image cpu = resampleToDomemaster(cube, spec, {.supersample = n});
    ASSERT_EQ(gpu.channels, cpu.channels);
    const double step = largestTexelStep(cube);
    const Comparison r = compare(cube, spec, n, gpu, cpu);
    EXPECT_EQ(r.nonFinite, 0) << what;
    EXPECT_LE(r.worst, step / 256 + 4e-6) << what << " (largest texel step " << step << ")";
    EXPECT_LE(r.worstCorner, 2 * step + 4e-6) << what;
    EXPECT_LE(r.worstAlpha, 2e-5) << what;
    EXPECT_LT(r.rimSkipped, spec.size * spec.size / 100) << what;
    std::printf(
        "[ %s ] worst |GPU-CPU| %.3g (bound %.3g), at cube corners %.3g, alpha %.3g, %d rim pixels "
        "skipped\n",
        what, r.worst, step / 256 + 4e-6, r.worstCorner, r.worstAlpha, r.rimSkipped);
}

// A smooth colour of direction (resample_test.cpp's seam test), different in each channel.
glm::dvec3 smooth(glm::dvec3 d) {
    const double v = 0.5 + 0.3 * d.x + 0.2 * d.z + 0.4 * d.x * d.z + 0.1 * d.y;
    return {v, 1 - v, 0.25 * v + 0.5 * d.y * d.y};
}
}  // namespace

class GpuResample : public ::testing::Test {
protected:
    void SetUp() override { m_context = gl::HeadlessContext::create(); }
    std::unique_ptr<gl::HeadlessContext> m_context;
};

TEST_F(GpuResample, MatchesTheCpuOnASmoothCube) {
    expectAgreement(cubeOf(64, smooth), {.size = 128}, 1, "180°, 1x1");
    expectAgreement(cubeOf(64, smooth), {.size = 128, .rimFeather = 3}, 3, "180°, feather 3, 3x3");
    expectAgreement(cubeOf(48, smooth), {.size = 96, .fovDegrees = 230, .rimFeather = 2}, 2,
                    "230°, 2x2");
    expectAgreement(cubeOf(40, smooth), {.size = 64, .fovDegrees = 360}, 2,
                    "360°: every face, the nadir");
}

TEST_F(GpuResample, MatchesTheCpuOnTheDirectionCube) {
    // Texels encode their own direction: the mapping itself is compared, seams and corners
    // included.
    expectAgreement(cubeOf(82, [](glm::dvec3 d) { return d; }), {.size = 128}, 2, "direction cube");
}

TEST_F(GpuResample, NonFiniteTexelsGiveFinitePixels) {
    // docs: a sample whose lookup meets a NaN or Inf texel contributes black, on both paths.
    CubeMap cube = cubeOf(32, smooth);
    const float nan = std::numeric_limits<float>::quiet_NaN(),
                inf = std::numeric_limits<float>::infinity();
    image::Image& top = cube.face(CubeFace::PosY);
    top.at(15, 15, 0) = nan;  // at the zenith
    top.at(20, 9, 1) = inf;
    top.at(3, 28, 2) = -inf;
    cube.face(CubeFace::NegZ).at(10, 2, 0) = nan;  // near the front horizon
    cube.face(CubeFace::PosX).at(0, 0, 1) = inf;   // at a cube corner
    expectAgreement(cube, {.size = 64, .rimFeather = 2}, 2, "NaN and Inf texels");
}

TEST_F(GpuResample, UploadPutsFaceKAtPositiveXPlusK) {
    // Each face a constant: the GPU must see face k where GL_TEXTURE_CUBE_MAP_POSITIVE_X + k is,
    // so the axis directions of dome space come out as the CPU's.
    CubeMap cube(8, {"R", "G", "B"});
    for (CubeFace f : k_cubeFaces)
        for (float& v : cube.face(f).pixels) v = float(int(f) + 1);
    const gl::Texture tex = uploadCubeMap(cube);
    const GpuResampler gpu;
    const DomemasterSpec spec{.size = 64, .fovDegrees = 360};
    const image::Image img = gpu.resample(tex.id(), spec, {.supersample = 1});
    auto at = [&](glm::dvec3 d) {
        const glm::dvec2 p = *domeToImage(spec, d);
        return img.at(int(p.x), int(p.y), 0);
    };
    EXPECT_EQ(at({0, 1, 0}), 3.0f) << "zenith: +y";
    EXPECT_EQ(at({0.05, 0, -1}), 6.0f) << "front: -z";
    EXPECT_EQ(at({0.05, 0, 1}), 5.0f) << "back: +z";
    EXPECT_EQ(at({1, 0.05, 0}), 1.0f) << "right: +x";
    EXPECT_EQ(at({-1, 0.05, 0}), 2.0f) << "left: -x";
}

TEST_F(GpuResample, BadSupersampleIsAClearError) {
    const GpuResampler gpu;
    const gl::Texture tex = uploadCubeMap(CubeMap(4, {"R", "G", "B"}));
    try {
        gpu.resample(tex.id(), {.size = 16}, {.supersample = 0});
        FAIL() << "expected an error";
    } catch (const Error& e) {
        EXPECT_STREQ(e.what(), "supersample must be in [1, 16] (got 0)");
    }
}
