// Issue 21 items 2 and 3 in CI: the uniform sphere (radius 0.9 pc, 64³ voxels, a star at its
// centre, seen whole from 40 pc) rendered on the GPU with the object-space multiple scattering,
// its escaping fraction against the exact one (the sphere's own Monte-Carlo, sphere.h, or
// 1 − e^{−τ} at a = 1). docs/accuracy.md "Multiple scattering: the uniform sphere" has every
// depth and preset at 256² and 1024² (dustdome bench sphere); these are the cases CI can afford.
// Not tested here: the hierarchy's error (measured there, not a target).
#include "dustdome/accuracy/sphere.h"
#include "dustdome/gl/context.h"
#include "dustdome/optics/extinction.h"
#include "dustdome/render/gpu_renderer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <memory>

using namespace dustdome;

namespace {
// A table for the sphere's voxels: their τ_sct is below 0.2 at every depth tested (τ = 5 over
// 29 voxels of radius), so rows to τ = 1 hold them; 101 rows of 200 000 photons.
const optics::ScatteringTable& sphereTable(double albedo) {
    static std::map<double, std::unique_ptr<optics::ScatteringTable>> tables;
    auto& t = tables[albedo];
    if (!t) {
        optics::ScatteringTableParams p;
        p.albedo = albedo;
        p.phase = std::make_shared<optics::HenyeyGreenstein>(0.6);
        p.grid = {.tauCount = 101, .tauMin = 0.0, .tauMax = 1.0, .muBins = 72};
        p.photons = 200000;
        p.seed = 5;
        t = std::make_unique<optics::ScatteringTable>(optics::computeScatteringTable(p));
    }
    return *t;
}

class SphereRender : public ::testing::Test {
protected:
    void SetUp() override {
        ctx = gl::HeadlessContext::create();
        gpu = std::make_unique<render::GpuRenderer>();
    }
    // The rendered and exact escaping fractions per channel R, V, B.
    void check(double tau, double albedo, scene::QualityPreset preset, double tolerance) {
        accuracy::SphereRenderCase c;
        c.opticalDepth = tau;
        c.albedo = albedo;
        c.grid = 64;
        c.image = 128;
        c.preset = preset;
        const accuracy::SphereRenderResult r = accuracy::renderSphereEscape(c, sphereTable(albedo), gpu.get());
        const optics::Rgb k = optics::channelExtinctionRatios(3.1);
        const double kc[3] = {k.r, k.g, k.b};
        const optics::HenyeyGreenstein hg(0.6);
        for (std::size_t ch = 0; ch < 3; ++ch) {
            // Channel c sees the depth k_c τ. The exact Monte-Carlo's standard error at 2^19
            // photons is below 0.3% at these depths; the tolerance is the target.
            const double exact = albedo == 1.0 ? -std::expm1(-kc[ch] * tau)
                                               : accuracy::simulateSphere({.opticalDepth = kc[ch] * tau, .albedo = albedo, .phase = &hg},
                                                                          1u << 19, 17)
                                                     .escapedScattered;
            std::printf("tau %g a %g preset %d channel %zu: rendered %.5f exact %.5f (%+.2f%%)\n", tau, albedo, int(preset),
                        ch, r.escaped[ch], exact, 100 * (r.escaped[ch] / exact - 1));
            EXPECT_NEAR(r.escaped[ch] / exact, 1.0, tolerance) << "channel " << ch;
        }
    }
    std::unique_ptr<gl::HeadlessContext> ctx;
    std::unique_ptr<render::GpuRenderer> gpu;
};
}  // namespace

TEST_F(SphereRender, EnergyIsConservedAtAlbedoOne) {
    // Item 2: at a = 1 every photon that interacts escapes: 1 − e^{−τ}, within 1%.
    check(1.0, 1.0, scene::QualityPreset::Final, 0.01);
}

TEST_F(SphereRender, FinalIsWithinThreePercentOfExact) {
    check(1.0, 0.6, scene::QualityPreset::Final, 0.03);
}

TEST_F(SphereRender, PreviewAndDraftAreWithinTheirTargetsAtTauFive) {
    // Item 3: preview within 10%, draft within 20%, where the hierarchy lost 77-79%.
    check(5.0, 0.6, scene::QualityPreset::Preview, 0.10);
    check(5.0, 0.6, scene::QualityPreset::Draft, 0.20);
}
