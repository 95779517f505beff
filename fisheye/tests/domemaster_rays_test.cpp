// The ray-caster's domemaster views (fisheye/domemaster_rays.h): the rays of a domemaster
// ray-cast directly, without cube faces. Against the domemaster mapping (the same direction at
// every pixel centre, the same pixels inside the circle, projection as the inverse, pixel solid
// angles summing to the dome's), and on the GPU against the CPU reference (the GLSL twin of the
// mapping), black outside the circle.
#include "dustdome/fisheye/domemaster.h"
#include "dustdome/fisheye/domemaster_rays.h"
#include "dustdome/gl/context.h"
#include "dustdome/render/view.h"

#include "gpu_agreement.h"
#include "test_scenes.h"

#include <gtest/gtest.h>

#include <glm/geometric.hpp>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/matrix.hpp>

#include <cmath>
#include <numbers>
#include <tuple>

using namespace dustdome;
using namespace dustdome::render::testing;

TEST(DomemasterView, MatchesTheDomemasterMapping) {
    const render::RenderCamera camera{{1.0, 2.0, 3.0},
                                      glm::dmat3(glm::rotate(glm::dmat4(1.0), 0.8, glm::dvec3(0.3, 1.0, -0.2)))};
    for (const double fov : {180.0, 220.0, 360.0})
        for (const double tilt : {0.0, 27.0}) {
            fisheye::DomemasterSpec spec;
            spec.size = 64;
            spec.fovDegrees = fov;
            spec.tiltDegrees = tilt;
            const glm::dmat3 cameraFromDome = glm::transpose(fisheye::domeFromCamera(spec));
            const render::View view = fisheye::domemasterView(camera, spec);
            double solidAngle = 0.0;
            for (int y = 0; y < spec.size; ++y)
                for (int x = 0; x < spec.size; ++x) {
                    const double u = 2.0 * (x + 0.5) / spec.size - 1.0, v = 2.0 * (y + 0.5) / spec.size - 1.0;
                    const auto dome = fisheye::imageToDome(spec, {x + 0.5, y + 0.5});
                    ASSERT_EQ(view.hasRay(u, v), dome.has_value()) << x << "," << y;
                    if (!dome) continue;
                    const glm::dvec3 world = camera.orientation * cameraFromDome * *dome;
                    const glm::dvec3 d = view.direction(u, v);
                    ASSERT_NEAR(glm::length(d - world), 0.0, 1e-12) << "fov " << fov << " tilt " << tilt << " at " << x << "," << y;
                    double pu = 0, pv = 0;
                    ASSERT_TRUE(view.project(d, pu, pv));
                    EXPECT_NEAR(pu, u, 1e-9);
                    EXPECT_NEAR(pv, v, 1e-9);
                    solidAngle += view.pixelSolidAngle(x, y);
                }
            // The cap within FOV/2 of the zenith: 2π (1 − cos(FOV/2)); the circle's pixels cover it
            // up to the rim's staircase (a relative ~1/size).
            const double cap = 2.0 * std::numbers::pi * (1.0 - std::cos(0.5 * fov * std::numbers::pi / 180.0));
            EXPECT_NEAR(solidAngle, cap, 3.0 * cap / spec.size) << "fov " << fov;
            double pu = 0, pv = 0;
            const glm::dvec3 beyond = camera.orientation * cameraFromDome * glm::dvec3(0.0, -1.0, 0.0);  // the nadir
            EXPECT_EQ(view.project(beyond, pu, pv), fov >= 360.0) << "fov " << fov;
        }
}

TEST(DomemasterView, AgreesWithTheCpuOnTheGpuAndIsBlackOutsideTheCircle) {
    // Tilted 30°: from inside the dust (with a background and a star in view) and from outside,
    // with multires. The GPU runs the GLSL twin of the mapping (domemaster_rays.glsl).
    const auto ctx = gl::HeadlessContext::create();
    setSoftwareGl(ctx->info().software);
    render::GpuRenderer gpu;
    const image::Image bg = gradientBackground(0.4, 0.01, 0.02);
    auto t = makeScene(k_box, {16, 16, 16}, clumpy, {{{0.1, 0.3, -0.2}}, {{-0.3, 0.2, 0.1}}}, 0.6, 0.6, 2);
    t->scene.background = &bg;
    render::MarchSettings s;
    for (const auto& [camera, fov, levels] :
         {std::tuple{render::RenderCamera{{0.05, -0.1, 0.2}, glm::dmat3(1.0)}, 180.0, 0},
          std::tuple{render::RenderCamera{{0.1, 0.2, 2.5}, glm::dmat3(1.0)}, 220.0, 1}}) {
        s.multiresLevels = levels;
        const fisheye::DomemasterSpec spec{24, fov, 30.0};
        const render::View view = fisheye::domemasterView(camera, spec);
        const image::Image g = gpu.render(t->scene, view, s);
        expectAgreement(compare(g, cpuWithGpuTable(gpu, t->scene, view, s)),
                        fov == 180.0 ? "fisheye inside" : "fisheye outside");
        double inside = 0.0;
        for (int y = 0; y < 24; ++y)
            for (int x = 0; x < 24; ++x) {
                const bool in = fisheye::imageToDome(spec, {x + 0.5, y + 0.5}).has_value();
                for (std::size_t c = 0; c < 3; ++c) {
                    if (!in) ASSERT_EQ(g.at(x, y, c), 0.0f) << "outside the circle at " << x << "," << y;
                    else inside += double(g.at(x, y, c));
                }
            }
        EXPECT_GT(inside, 0.0);
    }
}
