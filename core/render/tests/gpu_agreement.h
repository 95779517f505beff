#pragma once
// The GPU/CPU agreement checks of the ray-caster tests (core/render and fisheye's domemaster
// views): one bound, one comparison, shared by every test that renders on both.
#include "dustdome/image/exr.h"
#include "dustdome/render/gpu_renderer.h"
#include "dustdome/volumes/grid.h"

#include <glm/vec3.hpp>

namespace dustdome::render::testing {

inline const volumes::Box k_box{{-1, -1, -1}, {2, 2, 2}};

// A clumpy nebula: a shell with angular structure, so every texture is non-trivial.
double clumpy(glm::dvec3 p);

struct Diff {
    double maxAbs = 0, maxRef = 0, sumAbs = 0, sumRef = 0;
};
Diff compare(const image::Image& gpu, const image::Image& cpu);

// The bound depends on the GL: software (llvmpipe, CI) or a hardware GPU; the fixtures set it
// from the context.
void setSoftwareGl(bool software);
// The worst pixel's difference allowed, relative to the image's peak.
double worstAgreement();
// extra: a relative error the scene's own numerics add on top of the bound (for a phase
// function's resolved peak, the float angle's: ExtremesAgreeWithTheCpuAndStayFinite).
void expectAgreement(const Diff& d, const char* what, double extra = 0.0);

// A 48 × 24 equirectangular background, a smooth gradient distinct per channel.
image::Image gradientBackground(double base, double perColumn, double perRow);

// The CPU reference with the GPU's resampled table (RenderOptics::channelTable), so that the
// bound is the kernel's; the resampling's own error is bounded apart (channel_table_test.cpp
// and GpuRendererTest.AgreesWithTheExactTableWithinTheTablesStandardErrors).
image::Image cpuWithGpuTable(const GpuRenderer& gpu, RenderScene scene, const View& view, const MarchSettings& s);
// The GPU first: its render makes the table the CPU then reads.
Diff gpuAgainstCpu(GpuRenderer& gpu, const RenderScene& scene, const View& view, const MarchSettings& s);

}  // namespace dustdome::render::testing
