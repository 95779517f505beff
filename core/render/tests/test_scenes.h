#pragma once
// Small scenes for the renderer tests: owned volumes, depths and a table, and the RenderScene
// that points at them.
#include "dustdome/render/render_scene.h"
#include "dustdome/render/view.h"

#include <glm/geometric.hpp>

#include <array>
#include <functional>
#include <memory>
#include <vector>

namespace dustdome::render::testing {

// A scattering table for a and g with 101 τ rows on [0, tauMax], computed once per argument set
// per process.
const optics::ScatteringTable& testTable(double albedo, double g, double tauMax = 10.0,
                                         std::uint64_t photons = 40000);

struct TestStar {
    glm::dvec3 position;
    optics::Rgb luminosity{1.0, 1.0, 1.0};
};

// Owns what a RenderScene points at.
struct TestScene {
    std::unique_ptr<volumes::DustPyramid> pyramid;
    std::vector<std::unique_ptr<volumes::StarIllumination>> illumination;
    std::unique_ptr<volumes::EmissionGrid> emission;
    RenderScene scene;
};

// dust: V-band τ_sct per pc as a function of the voxel centre. Levels: pyramid levels (≥ 1).
std::unique_ptr<TestScene> makeScene(const volumes::Box& box, volumes::GridDims dims,
                                     const std::function<double(glm::dvec3)>& dust,
                                     const std::vector<TestStar>& stars, double albedo, double g,
                                     int levels = 1, double tableTauMax = 10.0,
                                     std::uint64_t tablePhotons = 40000);

// Exact single scattering along a ray through an optically thin uniform sphere of radius R
// (V-band scattering depth sigma per pc, albedo a, HG g) with a star of unit luminosity at its
// centre, the ray passing the star at impact parameter b (0 < b < R): per channel R, V, B.
// Independent of the renderer and of the optics library (test_scenes.cpp gives the formula).
std::array<double, 3> thinSphereSingleScattering(double R, double sigma, double b, double a, double g,
                                                 const optics::Rgb& k);

// Calls f(x, y, b) for every pixel of `view` from `camera`, b the distance from the origin (the
// thin sphere's star, thinSphereSingleScattering) to the ray through the pixel's centre.
template <typename F>
void forEachPixelImpact(const View& view, const RenderCamera& camera, F&& f) {
    for (int y = 0; y < view.height; ++y)
        for (int x = 0; x < view.width; ++x) {
            const glm::dvec3 d =
                view.direction(2.0 * (x + 0.5) / view.width - 1.0, 2.0 * (y + 0.5) / view.height - 1.0);
            f(x, y, glm::length(glm::cross(-camera.position, glm::normalize(d))));
        }
}

}  // namespace dustdome::render::testing
