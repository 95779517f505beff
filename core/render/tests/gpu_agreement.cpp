#include "gpu_agreement.h"

#include "dustdome/render/cpu_renderer.h"

#include <gtest/gtest.h>

#include <glm/geometric.hpp>

#include <cmath>
#include <string>

namespace dustdome::render::testing {

double clumpy(glm::dvec3 p) {
    const double r = glm::length(p);
    const double shell = std::exp(-std::pow((r - 0.55) / 0.15, 2));
    return 3.0 * shell * (1.0 + 0.8 * std::sin(7 * p.x) * std::cos(5 * p.y + 1.0)) + 0.05;
}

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
namespace {
bool g_softwareGl = true;
}  // namespace
void setSoftwareGl(bool software) { g_softwareGl = software; }
double worstAgreement() { return g_softwareGl ? 1e-4 : 0.02; }
void expectAgreement(const Diff& d, const char* what, double extra) {
    ::testing::Test::RecordProperty(std::string(what) + " mean relative", std::to_string(d.sumAbs / d.sumRef));
    ::testing::Test::RecordProperty(std::string(what) + " worst / peak", std::to_string(d.maxAbs / d.maxRef));
    const double mean = (g_softwareGl ? 1e-4 : 0.01) + extra, worst = worstAgreement() + extra;
    EXPECT_GT(d.maxRef, 0.0) << what;
    EXPECT_LT(d.sumAbs / d.sumRef, mean) << what << ": mean relative difference";
    EXPECT_LT(d.maxAbs, worst * d.maxRef) << what << ": worst pixel, relative to the peak";
}

image::Image gradientBackground(double base, double perColumn, double perRow) {
    image::Image bg(48, 24, {"R", "G", "B"});
    for (int y = 0; y < 24; ++y)
        for (int x = 0; x < 48; ++x)
            for (std::size_t c = 0; c < 3; ++c)
                bg.at(x, y, c) = float(base + perColumn * x + perRow * y + 0.1 * double(c));
    return bg;
}

// The CPU reference with the GPU's resampled table (RenderOptics::channelTable), so that the
// bound above is the kernel's; the resampling's own error is bounded apart (channel_table_test.cpp
// and GpuRendererTest.AgreesWithTheExactTableWithinTheTablesStandardErrors).
image::Image cpuWithGpuTable(const GpuRenderer& gpu, RenderScene scene, const View& view, const MarchSettings& s) {
    EXPECT_NE(gpu.channelTable(), nullptr);
    scene.optics.channelTable = gpu.channelTable();
    return renderCpu(scene, view, s);
}
// The GPU first: its render makes the table the CPU then reads.
Diff gpuAgainstCpu(GpuRenderer& gpu, const RenderScene& scene, const View& view, const MarchSettings& s) {
    const image::Image g = gpu.render(scene, view, s);
    return compare(g, cpuWithGpuTable(gpu, scene, view, s));
}

}  // namespace dustdome::render::testing
