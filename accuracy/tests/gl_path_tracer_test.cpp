// The reference's GL port (gl_path_tracer.h) against the CPU reference: two independent
// Monte-Carlo estimators of one image, compared per pixel and channel over both standard errors,
// and in total. Tolerance: 4 standard errors (a value beyond it once in ~16000 by chance).
#include "dustdome/accuracy/gl_path_tracer.h"
#include "dustdome/accuracy/path_tracer.h"
#include "dustdome/accuracy/report.h"
#include "dustdome/base/error.h"
#include "dustdome/gl/context.h"
#include "dustdome/optics/scattering_table.h"
#include "dustdome/testing/error_of.h"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>

using namespace dustdome;

namespace {

const optics::ScatteringTable& table() {
    // The scenes need one to be built; neither reference reads it.
    static const optics::ScatteringTable t = [] {
        optics::ScatteringTableParams p;
        p.albedo = 0.6;
        p.phase = std::make_shared<optics::HenyeyGreenstein>(0.6);
        p.photons = 5000;
        p.grid.tauCount = 50;
        return optics::computeScatteringTable(p);
    }();
    return t;
}

struct Agreement {
    double beyond4Sigma = 0;  // share of pixel-channels
    double sumRatio = 0, sumRatioError = 0;
};

Agreement compare(const accuracy::ReferenceImage& a, const accuracy::ReferenceImage& b) {
    std::size_t beyond = 0, n = 0;
    double sa = 0, sb = 0, va = 0, vb = 0;
    for (int y = 0; y < a.radiance.height; ++y)
        for (int x = 0; x < a.radiance.width; ++x)
            for (std::size_t c = 0; c < 3; ++c) {
                const double la = a.radiance.at(x, y, c), lb = b.radiance.at(x, y, c);
                const double ea = a.standardError.at(x, y, c), eb = b.standardError.at(x, y, c);
                sa += la, sb += lb, va += ea * ea, vb += eb * eb;
                ++n;
                if (std::abs(la - lb) > 4.0 * std::hypot(ea, eb)) ++beyond;
            }
    Agreement g;
    g.beyond4Sigma = double(beyond) / double(n);
    g.sumRatio = sb / sa;
    g.sumRatioError = g.sumRatio * std::sqrt(va / (sa * sa) + vb / (sb * sb));
    return g;
}

}  // namespace

TEST(ReferenceGl, AgreesWithTheCpuReferenceInDistribution) {
    const auto ctx = gl::HeadlessContext::create();
    const optics::HenyeyGreenstein phase(0.6);
    // Thin and dense dust, the camera outside and inside (the star's own neighbourhood).
    for (const accuracy::AccuracySceneSpec spec : {accuracy::AccuracySceneSpec{1.0, true, false},
                                                   accuracy::AccuracySceneSpec{10.0, true, false},
                                                   accuracy::AccuracySceneSpec{1.0, false, true}}) {
        SCOPED_TRACE(spec.name());
        const auto sc = accuracy::makeAccuracyScene(spec, table(), 16, 16);
        // Dense dust's paths vary more: twice the paths there keep the total resolved to 3%.
        const accuracy::ReferenceSettings rs{.samplesPerPixel = spec.tauAcross > 5 ? 512 : 256, .seed = 3};
        const accuracy::ReferenceImage cpu = accuracy::renderReference(sc->scene, phase, sc->view, rs);
        const accuracy::ReferenceImage gl = accuracy::renderReferenceGl(sc->scene, phase, sc->view, rs);
        EXPECT_EQ(gl.stats.paths, cpu.stats.paths);
        const Agreement g = compare(cpu, gl);
        std::printf("%s: %.2f%% beyond 4 sigma, sum GL/CPU %.4f +- %.4f\n", spec.name().c_str(), 100 * g.beyond4Sigma,
                    g.sumRatio, g.sumRatioError);
        // The paths' heavy tail near the star (docs/accuracy.md) makes a few pixels' standard
        // errors underestimates; 1% of them is what the CPU reference against itself allows
        // (reference_test.cpp's pooled-passes test).
        EXPECT_LE(g.beyond4Sigma, 0.01);
        EXPECT_GT(g.sumRatioError, 0.0);
        EXPECT_NEAR(g.sumRatio, 1.0, 4.0 * g.sumRatioError);
        // The test has power: the total is resolved to better than 3%.
        EXPECT_LT(4.0 * g.sumRatioError, 0.03);
    }
}

TEST(ReferenceGl, IsDeterministicAndRefusesWhatItDoesNotPort) {
    const auto ctx = gl::HeadlessContext::create();
    const optics::HenyeyGreenstein phase(0.6);
    auto sc = accuracy::makeAccuracyScene({1.0, true, false}, table(), 16, 12);
    const accuracy::ReferenceSettings rs{.samplesPerPixel = 32, .seed = 9};
    const accuracy::ReferenceImage a = accuracy::renderReferenceGl(sc->scene, phase, sc->view, rs);
    const accuracy::ReferenceImage b = accuracy::renderReferenceGl(sc->scene, phase, sc->view, rs);
    EXPECT_EQ(a.radiance.pixels, b.radiance.pixels);
    double lit = 0;
    for (float v : a.radiance.pixels) lit += double(v);
    EXPECT_GT(lit, 0.0);
    sc->scene.stars.resize(9, sc->scene.stars[0]);
    EXPECT_THROW(accuracy::renderReferenceGl(sc->scene, phase, sc->view, rs), Error);
    sc->scene.stars.resize(1);
    // The medium is the CPU reference's (medium_scales.h), its checks included.
    const_cast<volumes::DustGrid&>(sc->scene.dust->level(0)).at(3, 0, 0) = std::nanf("");
    EXPECT_EQ(dustdome::testing::errorOf([&] { accuracy::renderReferenceGl(sc->scene, phase, sc->view, rs); }),
              "reference: dust voxel 3 is nan; depths must be finite and >= 0");
}
