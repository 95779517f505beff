// The forward model of paper 001 eq. 1-2 against dustdome's 3D CPU renderer, and its adjoint
// against finite differences.
#include "dustdome/reconstruct/forward_model.h"

#include "dustdome/optics/phase_function.h"
#include "dustdome/optics/scattering_table.h"
#include "dustdome/render/cpu_renderer.h"
#include "dustdome/volumes/axisymmetric.h"
#include "dustdome/volumes/illumination.h"
#include "dustdome/volumes/pyramid.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <numbers>
#include <random>

namespace dustdome::reconstruct {
namespace {

// A bipolar shell of gas and an equatorial torus of dust, both empty at the star and gone well
// inside ρ = 1 (so that nothing is cut by the map's or the 3D box's edge).
double shellGas(double r, double z) {
    const double rho = std::hypot(r, z);
    return 0.8 * std::exp(-std::pow((rho - 0.45) / 0.12, 2)) *
           (1.0 + 0.6 * z * z / (rho * rho + 1e-9)) * (1.0 + 0.3 * z);
}
double torusDust(double r, double z) {
    const double rho = std::hypot(r, z);
    return 0.4 * std::exp(-std::pow((rho - 0.5) / 0.12, 2)) * std::exp(-std::pow(z / 0.35, 2));
}

Map mapOf(int nr, int nz, double extent, const std::function<double(double, double)>& f) {
    Map m(nr, nz, extent, extent);
    for (int iz = 0; iz < nz; ++iz)
        for (int ir = 0; ir < nr; ++ir)
            m.at(ir, iz) = f((ir + 0.5) * m.cellR(), -extent + (iz + 0.5) * m.cellZ());
    return m;
}

// Exact single scattering as a table (DESIGN.md "Table normalization": S → τ p(μ)/(2π)), linear
// in τ, so that the 3D renderer computes exactly the model of paper 001 eq. 2 for thin voxels
// instead of a Monte-Carlo estimate.
optics::ScatteringTable singleScatteringTable(double g) {
    optics::TableGrid grid{.tauCount = 2, .tauMin = 0.0, .tauMax = 1.0, .muBins = 4000};
    const optics::HenyeyGreenstein hg(g);
    std::vector<float> values(grid.size()), err(grid.size(), 0.0f);
    for (int row = 0; row < grid.tauCount; ++row)
        for (int k = 0; k < grid.muBins; ++k)
            values[std::size_t(row) * std::size_t(grid.muBins) + std::size_t(k)] =
                float(grid.tau(row) * hg.pdf(grid.muCentre(k)) / (2.0 * std::numbers::pi));
    return optics::ScatteringTable(grid, std::move(values), std::move(err));
}

struct RendererComparison {
    double maxDifference = 0.0;  // max |model - renderer| over the image
    double peak = 0.0;           // max of the renderer's image
    double tolerance = 0.0;
    double scattered = 0.0;  // max of the scattered light alone (model, Φ = 0 subtracted)
    double absorbed = 0.0;   // max of the emission the dust absorbs (model)
};

// Both discretisations of one nebula at one orientation, compared on a 32x32 image.
RendererComparison compareWithRenderer(double inclination, double orientation) {
    const double extent = 1.0, half = 1.05;  // map extent; image and box half-width
    const int pixels = 32, voxels = 96;
    Nebula neb;
    neb.gas = mapOf(64, 128, extent, shellGas);
    neb.dust = mapOf(64, 128, extent, torusDust);
    neb.scalars = {.emissionScale = 1.0, .dustScale = 1.0, .starLuminosity = 20.0};
    neb.optics = {.albedo = 0.6, .g = 0.6};
    ImageGeometry geo{.width = pixels,
                      .height = pixels,
                      .pixelSize = 2.0 * half / pixels,
                      .centerX = pixels / 2.0,
                      .centerY = pixels / 2.0,
                      .inclinationDeg = inclination,
                      .orientationDeg = orientation};
    MarchOptions march;
    march.stepCells = 0.25;
    const std::vector<double> model = renderImage(neb, geo, ModelTerms::Full, march);
    Nebula dark = neb;
    dark.scalars.starLuminosity = 0.0;
    const std::vector<double> noStar = renderImage(dark, geo, ModelTerms::Full, march);
    const std::vector<double> noDust = renderImage(neb, geo, ModelTerms::EmissionOnly, march);

    // The same nebula revolved into 3D grids (volumes::revolveMap, the same placement).
    const volumes::MemoryBudget budget = volumes::MemoryBudget::system();
    volumes::AxisymmetricPlacement placement;
    placement.inclinationDeg = inclination;
    placement.orientationDeg = orientation;
    const volumes::Box box{glm::dvec3(-half), glm::dvec3(2.0 * half)};
    const volumes::GridDims dims{voxels, voxels, voxels};
    volumes::DustGrid dust =
        volumes::revolveMap(neb.dust.toVolumesMap(), placement, dims, box, budget, "dust");
    const volumes::EmissionGrid emission = volumes::revolveEmission(
        neb.gas.toVolumesMap(), placement, glm::vec3(1.0f), dims, box, budget);
    const double voxel = dust.voxelLength();
    const volumes::DustPyramid pyramid(std::move(dust), 1, budget);
    const volumes::StarIllumination illumination(pyramid, glm::dvec3(0.0), budget);
    const optics::ScatteringTable table = singleScatteringTable(neb.optics.g);
    render::RenderScene scene;
    scene.dust = &pyramid;
    scene.emission = &emission;
    scene.stars.push_back({glm::dvec3(0.0), {20.0, 20.0, 20.0}, &illumination});
    scene.optics.albedo = neb.optics.albedo;
    scene.optics.table = &table;
    // A distant camera with a narrow field: rays are parallel to 1e-3 across the nebula.
    const double distance = 1000.0;
    render::RenderCamera camera;
    camera.position = glm::dvec3(0.0, 0.0, distance);
    const render::View view = render::perspectiveView(
        camera, 2.0 * std::atan(half / distance) * 180.0 / std::numbers::pi, pixels, pixels);
    render::MarchSettings settings;
    settings.stepVoxels = 0.25;
    settings.drawStars = false;
    const image::Image img = render::renderCpu(scene, view, settings);

    RendererComparison c;
    for (int y = 0; y < pixels; ++y)
        for (int x = 0; x < pixels; ++x) {
            const double r = img.at(x, y, 1);  // G: the V band, extinction ratio 1
            c.peak = std::max(c.peak, r);
            const std::size_t i = std::size_t(y * pixels + x);
            c.maxDifference = std::max(c.maxDifference, std::abs(model[i] - r));
            c.scattered = std::max(c.scattered, model[i] - noStar[i]);
            c.absorbed = std::max(c.absorbed, noDust[i] - noStar[i]);
        }
    // The two discretisations differ by (each a bound on the image, relative to its peak):
    //  - the renderer's voxel sphere (cpu_renderer.cpp): the starlight's depth stops R = 0.62 l
    //    short of the sample and the camera-side transmittance starts R - ds/2 later, each
    //    brightening scattered light by at most exp(σ_max R / a) - 1;
    //  - interpolation: trilinear on the revolved voxels and bilinear on the map, each off by
    //    h² |f''| / 8 at worst, |f''| / f ≤ 2 / w² for the Gaussian shells of width w = 0.12,
    //    the voxel (h = l) dominating the map cell (h = 1/64);
    //  - the star depth by the renderer's sweep, first order in l (illumination.h): at most the
    //    depth across one voxel, σ_max l / a, in the exponent.
    const double sigmaMax = 0.4, w = 0.12, R = optics::k_voxelSphereRadius * voxel;
    const double sphere = 2.0 * (std::exp(sigmaMax * R / neb.optics.albedo) - 1.0);
    const double interpolation = 2.0 * voxel * voxel * (2.0 / (w * w)) / 8.0;
    const double sweep = sigmaMax * voxel / neb.optics.albedo;
    c.tolerance = (sphere + interpolation + sweep) * c.peak;
    return c;
}

TEST(ForwardModel, AgreesWithTheCpuRendererOnTheRevolvedNebula) {
    for (const auto& [inclination, orientation] :
         std::vector<std::pair<double, double>>{{90.0, 0.0}, {50.0, 30.0}}) {
        const RendererComparison c = compareWithRenderer(inclination, orientation);
        SCOPED_TRACE("inclination " + std::to_string(inclination));
        ASSERT_GT(c.peak, 0.1);
        // Both dust terms are far larger than the tolerance, so a wrong factor in either fails.
        EXPECT_GT(c.scattered, 2.0 * c.tolerance);
        EXPECT_GT(c.absorbed, 2.0 * c.tolerance);
        EXPECT_LT(c.maxDifference, c.tolerance)
            << "peak " << c.peak << " tolerance " << c.tolerance / c.peak << " of the peak";
        std::cout << "[ model vs renderer ] inclination " << inclination << ": max difference "
                  << c.maxDifference / c.peak << " of the peak (tolerance " << c.tolerance / c.peak
                  << ")\n";
    }
}

TEST(ForwardModel, EmissionOnlyIsTheProjectedGasAndFullReducesToItWithoutDust) {
    Nebula neb;
    neb.gas = mapOf(16, 32, 1.0, shellGas);
    neb.dust = Map(16, 32, 1.0, 1.0, 0.0);
    neb.scalars.starLuminosity = 5.0;
    ImageGeometry geo{.width = 24,
                      .height = 24,
                      .pixelSize = 2.0 / 24,
                      .centerX = 12,
                      .centerY = 12,
                      .inclinationDeg = 70.0,
                      .orientationDeg = 15.0};
    const auto a = renderImage(neb, geo, ModelTerms::EmissionOnly);
    const auto b = renderImage(neb, geo, ModelTerms::Full);
    double peak = 0.0;
    for (std::size_t i = 0; i < a.size(); ++i) {
        EXPECT_NEAR(a[i], b[i], 1e-12);  // no dust: no absorption, no scattering
        peak = std::max(peak, a[i]);
    }
    EXPECT_GT(peak, 0.1);
    // The central ray at i = 90 crosses the shell twice: ∫ g dz along the line of sight.
    double column = 0.0;
    const int n = 20000;
    for (int k = 0; k < n; ++k) {
        const double z = -1.4 + 2.8 * (k + 0.5) / n;
        column += neb.gas.sample(std::abs(z), 0.0) * 2.8 / n;
    }
    geo.inclinationDeg = 90.0;
    geo.orientationDeg = 0.0;
    geo.width = geo.height = 1;
    geo.centerX = geo.centerY = 0.5;
    // Midpoint rule at half a cell on a bilinear profile: second order, (h/2)² |g''| / 24 per
    // unit length; 1e-3 of the column is far above that and far below any wrong factor.
    EXPECT_NEAR(renderImage(neb, geo, ModelTerms::EmissionOnly)[0], column, 1e-3 * column);
}

// A small nebula with random maps: gas in [0.2, 1.2), dust in [0.1, 0.9).
Nebula randomNebula(int nr, int nz, std::mt19937& rng) {
    std::uniform_real_distribution<double> u(0.0, 1.0);
    Nebula neb;
    neb.gas = Map(nr, nz, 1.0, 1.0);
    neb.dust = Map(nr, nz, 1.0, 1.0);
    for (double& v : neb.gas.values) v = 0.2 + u(rng);
    for (double& v : neb.dust.values) v = 0.1 + 0.8 * u(rng);
    neb.scalars = {.emissionScale = 0.7, .dustScale = 1.3, .starLuminosity = 4.0};
    return neb;
}

// Central differences on every map cell and scalar of a small random nebula.
TEST(ForwardModel, AdjointGradientMatchesFiniteDifferences) {
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    Nebula neb = randomNebula(6, 10, rng);
    neb.optics = {.albedo = 0.55, .g = 0.5};
    const ImageGeometry geo{.width = 10,
                            .height = 9,
                            .pixelSize = 0.25,
                            .centerX = 5.2,
                            .centerY = 4.4,
                            .inclinationDeg = 63.0,
                            .orientationDeg = 20.0};
    std::vector<double> target(90), weights(90, 1.0);
    for (double& t : target) t = u(rng);
    weights[7] = 0.0;
    weights[33] = 0.5;
    for (ModelTerms terms : {ModelTerms::EmissionOnly, ModelTerms::Full}) {
        const LossAndGradient lg = lossAndGradient(neb, geo, terms, target, weights);
        const auto loss = [&](const Nebula& n) {
            return lossAndGradient(n, geo, terms, target, weights).loss;
        };
        std::vector<double> analytic, numeric;
        const auto probe = [&](double& value, double g) {
            const double h = 1e-5 * std::max(1.0, std::abs(value)), v0 = value;
            value = v0 + h;
            const Nebula plus = neb;
            value = v0 - h;
            const Nebula minus = neb;
            value = v0;
            numeric.push_back((loss(plus) - loss(minus)) / (2.0 * h));
            analytic.push_back(g);
        };
        for (std::size_t i = 0; i < neb.gas.size(); ++i)
            probe(neb.gas.values[i], lg.gradient.gas[i]);
        probe(neb.scalars.emissionScale, lg.gradient.emissionScale);
        if (terms == ModelTerms::Full) {
            for (std::size_t i = 0; i < neb.dust.size(); ++i)
                probe(neb.dust.values[i], lg.gradient.dust[i]);
            probe(neb.scalars.dustScale, lg.gradient.dustScale);
            probe(neb.scalars.starLuminosity, lg.gradient.starLuminosity);
        }
        double scale = 0.0;
        for (double g : numeric) scale = std::max(scale, std::abs(g));
        ASSERT_GT(scale, 1e-3);
        // Central differences with h = 1e-5 err by h² |f'''| / 6 ~ 1e-10 relative, rounding by
        // ε |f| / h ~ 1e-11: 1e-6 of the largest component leaves room for neither a wrong term
        // nor a missing factor.
        for (std::size_t i = 0; i < numeric.size(); ++i)
            EXPECT_NEAR(analytic[i], numeric[i], 1e-6 * scale + 1e-5 * std::abs(numeric[i]))
                << "component " << i << (terms == ModelTerms::Full ? " (full)" : " (emission)");
    }
}

// The precomputed paths an optimization uses (RayPlan, StarDepthOperator, ProjectionMatrix) and
// the variable projection of the linear scalars, against the direct model above.
TEST(ForwardModel, PlansOperatorsAndSolvedScalarsGiveTheDirectModel) {
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    const Nebula neb = randomNebula(8, 14, rng);
    const ImageGeometry geo{.width = 12,
                            .height = 11,
                            .pixelSize = 0.2,
                            .centerX = 6.3,
                            .centerY = 5.4,
                            .inclinationDeg = 58.0,
                            .orientationDeg = -35.0};
    // The target: this nebula's image with other scalars and some noise, so that the scalars
    // the variable projection solves for lie inside their bounds.
    Nebula other = neb;
    other.scalars.emissionScale = 0.9;
    other.scalars.starLuminosity = 6.0;
    std::vector<double> target = renderImage(other, geo, ModelTerms::Full), weights(132, 1.0);
    for (double& t : target) t += 0.05 * (u(rng) - 0.5);
    weights[5] = 0.0;
    const RayPlan plan(neb, geo);
    const StarDepthOperator depth(8, 14, 1.0, 1.0, MarchOptions{}.stepCells);
    // The sparse τ* is starDepth()'s sum in another order: equal to rounding.
    const Map direct = starDepth(neb.dust, MarchOptions{}.stepCells);
    const std::vector<double> sparse = depth.apply(neb.dust.values);
    for (std::size_t c = 0; c < sparse.size(); ++c) EXPECT_NEAR(sparse[c], direct.values[c], 1e-12);
    const LossAndGradient a = lossAndGradient(neb, geo, ModelTerms::Full, target, weights);
    const LossAndGradient b =
        lossAndGradient(neb, plan, ModelTerms::Full, target, weights, &depth);
    EXPECT_NEAR(a.loss, b.loss, 1e-12 * a.loss);
    for (std::size_t c = 0; c < a.gradient.dust.size(); ++c)
        EXPECT_NEAR(a.gradient.dust[c], b.gradient.dust[c], 1e-10);
    // The emission-only image as a matrix with float weights: 1e-6 of the image (float's 6e-8
    // per weight, summed over a ray's few hundred entries of one sign).
    const ProjectionMatrix P(plan);
    const std::vector<double> march = renderImage(neb, plan, ModelTerms::EmissionOnly);
    const std::vector<double> product = P.apply(neb.gas.values);
    double peak = 0.0;
    for (double v : march) peak = std::max(peak, v);
    ASSERT_GT(peak, 0.1);
    for (std::size_t i = 0; i < march.size(); ++i)
        EXPECT_NEAR(neb.scalars.emissionScale * product[i], march[i], 1e-6 * peak);  // P: k_e = 1
    const LossAndGradient e = lossAndGradient(neb, plan, ModelTerms::EmissionOnly, target, weights);
    const LossAndGradient m = P.lossAndGradient(neb.gas, neb.scalars.emissionScale, target, weights);
    EXPECT_NEAR(m.loss, e.loss, 1e-6 * e.loss);
    for (std::size_t c = 0; c < e.gradient.gas.size(); ++c)
        EXPECT_NEAR(m.gradient.gas[c], e.gradient.gas[c], 1e-6 * std::abs(e.gradient.gas[c]) + 1e-9);
    EXPECT_NEAR(m.gradient.emissionScale, e.gradient.emissionScale,
                1e-6 * std::abs(e.gradient.emissionScale));

    // Variable projection: the solved k_e and Φ minimize the loss (any change raises it), and
    // the gradient with respect to the maps is that of the loss minimized over them (central
    // differences of the re-solved loss).
    const LinearScalars both{.emissionScale = true, .starLuminosity = true};
    const LossAndGradient v =
        lossAndGradient(neb, plan, ModelTerms::Full, target, weights, &depth, both);
    ASSERT_GT(v.scalars.emissionScale, 0.0);
    ASSERT_GT(v.scalars.starLuminosity, 0.0);  // an interior solution: both bounds inactive
    for (const auto& [dk, dp] : std::vector<std::pair<double, double>>{
             {1.01, 1.0}, {0.99, 1.0}, {1.0, 1.01}, {1.0, 0.99}}) {
        Nebula n = neb;
        n.scalars.emissionScale = v.scalars.emissionScale * dk;
        n.scalars.starLuminosity = v.scalars.starLuminosity * dp;
        EXPECT_GT(lossAndGradient(n, plan, ModelTerms::Full, target, weights, &depth).loss, v.loss);
    }
    double scale = 0.0;
    for (double g : v.gradient.dust) scale = std::max(scale, std::abs(g));
    ASSERT_GT(scale, 1e-3);
    for (std::size_t c : {std::size_t(3), std::size_t(40), std::size_t(77)}) {
        const double h = 1e-5, v0 = neb.dust.values[c];
        Nebula plus = neb, minus = neb;
        plus.dust.values[c] = v0 + h;
        minus.dust.values[c] = v0 - h;
        const double fd =
            (lossAndGradient(plus, plan, ModelTerms::Full, target, weights, &depth, both).loss -
             lossAndGradient(minus, plan, ModelTerms::Full, target, weights, &depth, both).loss) /
            (2.0 * h);
        // As the adjoint test: central differences err by ~1e-10 relative.
        EXPECT_NEAR(v.gradient.dust[c], fd, 1e-6 * scale) << "cell " << c;
    }
}

TEST(ForwardModel, StarDepthIsTheRadialIntegralOfTheDust) {
    // Uniform dust: τ* is the distance to the star times the density (clamped edges included).
    const Map dust(8, 16, 1.0, 1.0, 0.7);
    const Map depth = starDepth(dust, 0.5);
    for (int iz = 0; iz < 16; ++iz)
        for (int ir = 0; ir < 8; ++ir) {
            const double rc = (ir + 0.5) / 8.0, zc = -1.0 + (iz + 0.5) / 8.0;
            EXPECT_NEAR(depth.at(ir, iz), 0.7 * std::hypot(rc, zc), 1e-12);
        }
}

}  // namespace
}  // namespace dustdome::reconstruct
