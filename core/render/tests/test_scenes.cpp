#include "test_scenes.h"

#include "dustdome/optics/extinction.h"

#include <cmath>
#include <map>
#include <numbers>
#include <tuple>
#include <mutex>

namespace dustdome::render::testing {

const optics::ScatteringTable& testTable(double albedo, double g, double tauMax,
                                         std::uint64_t photons) {
    static std::mutex mutex;
    static std::map<std::tuple<double, double, double, std::uint64_t>,
                    std::unique_ptr<optics::ScatteringTable>>
        tables;
    std::lock_guard lock(mutex);
    auto& slot = tables[{albedo, g, tauMax, photons}];
    if (!slot) {
        optics::ScatteringTableParams p;
        p.albedo = albedo;
        p.phase = std::make_shared<optics::HenyeyGreenstein>(g);
        // The scene preparer's μ grid for this g (AnimatedScatteringTables::tableAt).
        p.grid = optics::forwardPeakGrid({.tauCount = 101, .tauMin = 0.0, .tauMax = tauMax, .muBins = 72}, *p.phase);
        p.photons = photons;
        p.seed = 7;
        slot = std::make_unique<optics::ScatteringTable>(optics::computeScatteringTable(p));
    }
    return *slot;
}

std::unique_ptr<TestScene> makeScene(const volumes::Box& box, volumes::GridDims dims,
                                     const std::function<double(glm::dvec3)>& dust,
                                     const std::vector<TestStar>& stars, double albedo, double g,
                                     int levels, double tableTauMax, std::uint64_t tablePhotons) {
    const volumes::MemoryBudget budget = volumes::MemoryBudget::system();
    volumes::DustGrid grid(dims, box, budget, "test dust");
    for (int k = 0; k < dims.nz; ++k)
        for (int j = 0; j < dims.ny; ++j)
            for (int i = 0; i < dims.nx; ++i) grid.at(i, j, k) = float(dust(grid.voxelCenter(i, j, k)));
    auto t = std::make_unique<TestScene>();
    t->pyramid = std::make_unique<volumes::DustPyramid>(grid, levels, budget);
    t->scene.dust = t->pyramid.get();
    for (const TestStar& s : stars) {
        t->illumination.push_back(std::make_unique<volumes::StarIllumination>(*t->pyramid, s.position, budget));
        t->scene.stars.push_back({s.position, s.luminosity, t->illumination.back().get()});
    }
    t->scene.optics.albedo = albedo;
    t->scene.optics.extinctionRatio = optics::channelExtinctionRatios(3.1);
    t->scene.optics.table = &testTable(albedo, g, tableTauMax, tablePhotons);
    return t;
}

// Exact single scattering along a ray through an optically thin uniform sphere of radius R
// (V-band scattering depth sigma per pc) with a star of unit luminosity at its centre, the ray
// passing the star at impact parameter b (by symmetry only b matters; below, the ray runs along
// −z towards a camera at +z): the integral of DESIGN.md "Table normalization",
//     L_c = ∫ σ_c p(μ)/(2π) · 1/(4π r²) · exp(−k_c σ (s_in + r)/a) ds,
// over the chord z ∈ [−h, h], h = √(R² − b²), with r = √(b² + z²), μ = z/r (the camera at +z),
// s_in = h − z the camera ray's path in the dust, σ_c = k_c σ, and the Henyey-Greenstein phase
// function written out here (Henyey & Greenstein 1941; paper 000 eq. 1), normalized over μ:
//     p(μ) = (1 − g²) / (2 (1 + g² − 2gμ)^{3/2}),
// so that the reference shares no code with the renderer or the optics library. Midpoint rule in
// the scattering angle θ (z = b cot θ, ds = b dθ / sin²θ), where the forward peak is smooth:
// 20000 steps between θ(h) and π − θ(h) are exact to far below 1e-4 for θ(h) ≥ 0.1 (error
// ∝ h² f'' with f ∝ θ^-3 at g → 1).
std::array<double, 3> thinSphereSingleScattering(double R, double sigma, double b, double a, double g,
                                                 const optics::Rgb& k) {
    const double h = std::sqrt(R * R - b * b);
    const double theta0 = std::atan2(b, h), theta1 = std::numbers::pi - theta0;
    const int n = 20000;
    const double dTheta = (theta1 - theta0) / n;
    const double kc[3] = {k.r, k.g, k.b};
    std::array<double, 3> out{0, 0, 0};
    for (int i = 0; i < n; ++i) {
        const double theta = theta0 + (i + 0.5) * dTheta;
        const double mu = std::cos(theta), r = b / std::sin(theta), z = r * mu;
        const double ds = b / (std::sin(theta) * std::sin(theta)) * dTheta;
        const double p = (1 - g * g) / (2 * std::pow(1 + g * g - 2 * g * mu, 1.5));
        for (int c = 0; c < 3; ++c)
            out[std::size_t(c)] += kc[c] * sigma * p / (2 * std::numbers::pi) / (4 * std::numbers::pi * r * r) *
                                   std::exp(-kc[c] * sigma * ((h - z) + r) / a) * ds;
    }
    return out;
}

}  // namespace dustdome::render::testing
