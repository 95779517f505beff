#pragma once
// The forward model of paper 001 (eq. 1 and 2) on axisymmetric maps, with its exact adjoint.
//
// A nebula is two 2D maps over (r, z) - distance from the symmetry axis and height along it -
// revolved around the axis (paper 001 section 3, Fig. 3): the gas emission g and the dust density
// d (V-band scattering depth per unit length, as volumes::DustGrid stores it). The axis is placed
// by the inclination and orientation of volumes::AxisymmetricPlacement (axisymmetric.h). The
// image is an orthographic projection along the line of sight -Z; pixel (x, y) (x right, y down)
// looks at the image-plane point X = (x + 0.5 - cx) p, Y = -(y + 0.5 - cy) p, with p the pixel
// size and (cx, cy) the pixel position of the central star (the nebula's centre, on the axis).
//
// Radiance along a pixel's ray (paper 001 eq. 1, the single-scattering source of eq. 2):
//   L = ∫ T(s) [ k_e g(x) + k_d d(x) p(μ)/(2π) Φ/(4π ρ²) exp(-k_d τ*(x)/a) ] ds,
//   T(s) = exp(-∫_camera^s k_d d / a),   τ*(x) = ∫_star^x d  (the radial path, paper 001 Fig. 10)
// with a the albedo (τ_opt = τ_sct / a, DESIGN.md "Albedo and depths"), p the Henyey-Greenstein
// phase function normalized over μ (optics/phase_function.h), μ the cosine between the
// starlight's direction (star → x) and the direction to the camera (+Z), ρ = |x - star|, Φ the
// star's luminosity. This is the renderer's model (paper 000 eq. 2, DESIGN.md "Table
// normalization": S → τ p(μ)/(2π) for thin voxels, flux Φ/(4πρ²)); paper 001 eq. 2 writes the
// star's light without the 1/ρ² fall-off, which we keep because it is the physics and because
// the 3D renderer must agree (docs/reconstruct.md, "Deviations").
//
// The three global scalars k_e (emission scale), k_d (dust scale) and Φ are the paper's "relative
// intensity scale between the gas emission and the dust absorption" and "overall intensity of the
// central star" (section 5); which of them are free depends on the pipeline (optimizer.h).
//
// Discretisation: rays are marched through the map's bounding sphere with the midpoint rule in
// steps of `stepCells` map cells; maps are sampled bilinearly between cell centres as
// volumes::AxisymmetricMap::sample does; τ* is precomputed at the map's cell centres by the
// midpoint rule along the radial line (paper 001 section 4, Fig. 10) and sampled bilinearly.
// The adjoint differentiates exactly this discrete model.
#include "dustdome/volumes/axisymmetric.h"

#include <cstdint>
#include <vector>

namespace dustdome::reconstruct {

// A map over (r, z) in double precision: nr cells in r ∈ [0, radius], nz cells in
// z ∈ [-halfHeight, halfHeight], values[ir + nr * iz]; cell centres at ((ir + 0.5) dr,
// -halfHeight + (iz + 0.5) dz).
struct Map {
    int nr = 0, nz = 0;
    double radius = 1.0, halfHeight = 1.0;
    std::vector<double> values;

    Map() = default;
    Map(int nr_, int nz_, double radius_, double halfHeight_, double value = 0.0)
        : nr(nr_),
          nz(nz_),
          radius(radius_),
          halfHeight(halfHeight_),
          values(std::size_t(nr_) * std::size_t(nz_), value) {}
    std::size_t size() const { return values.size(); }
    double& at(int ir, int iz) {
        return values[std::size_t(ir) + std::size_t(nr) * std::size_t(iz)];
    }
    double at(int ir, int iz) const {
        return values[std::size_t(ir) + std::size_t(nr) * std::size_t(iz)];
    }
    double cellR() const { return radius / nr; }
    double cellZ() const { return 2.0 * halfHeight / nz; }
    // Bilinear as volumes::AxisymmetricMap::sample (clamped to the edge cells, 0 outside).
    double sample(double r, double z) const;
    // The same map resampled (bilinearly) to nr x nz cells over the same extent.
    Map resampled(int nr, int nz) const;
    volumes::AxisymmetricMap toVolumesMap() const;
};

struct ImageGeometry {
    int width = 0, height = 0;
    double pixelSize = 1.0;               // map length units per pixel
    double centerX = 0.0, centerY = 0.0;  // the star's pixel position (continuous; W/2: centre)
    double inclinationDeg = 90.0;         // volumes::AxisymmetricPlacement conventions
    double orientationDeg = 0.0;
};

struct ModelOptics {
    double albedo = 0.6;  // paper 000 section 4.1: a = 0.6, g = 0.6 for interstellar dust
    double g = 0.6;
};

struct ModelScalars {
    double emissionScale = 1.0;   // k_e
    double dustScale = 1.0;       // k_d
    double starLuminosity = 0.0;  // Φ
};

enum class ModelTerms {
    EmissionOnly,  // paper 001 eq. 4 / eq. 5: L = ∫ k_e g ds (radio or infrared image)
    Full,          // paper 001 eq. 1 with eq. 2
};

struct MarchOptions {
    double stepCells = 0.5;  // ray step in map cells (the smaller of dr and dz)
    // ρ is floored at this many cells when forming 1/ρ², so the star's own cell stays finite
    // (the renderer uses the mean of 1/r² over its voxel sphere, DESIGN.md "Illumination").
    double minStarDistanceCells = 0.5;
};

struct Nebula {
    Map gas;   // emission per unit length (before k_e)
    Map dust;  // scattering depth per unit length (before k_d); same dimensions as gas
    ModelScalars scalars;
    ModelOptics optics;
};

// τ*(cell centre) = ∫ d along the segment from the star (r = z = 0) to each cell centre.
Map starDepth(const Map& dust, double stepCells);

// What the march of one image needs that does not depend on the maps' values: for every pixel's
// ray, the samples inside the map in order from the camera, each with the cells it interpolates
// and their bilinear weights and its p(μ)/(2π) · 1/(4π ρ²). Built once per geometry, map size
// and g, then reused by every evaluation of an optimization stage: the geometry (two square
// roots, the bilinear lookup and the phase function per sample) costs as much as the march.
class RayPlan {
public:
    RayPlan(const ImageGeometry& geometry, int nr, int nz, double radius, double halfHeight,
            double g, const MarchOptions& options = {});
    // The plan for `nebula`'s map dimensions and phase function.
    RayPlan(const Nebula& nebula, const ImageGeometry& geometry, const MarchOptions& options = {});

    struct Sample {
        std::uint32_t cell;  // the lower of the four cells (ir0 + nr iz0)
        float wr, wz;        // bilinear weights of the +r and +z neighbours
        float phaseFlux;     // p(μ)/(2π) · 1/(4π max(ρ², ρ_min²))
    };
    const ImageGeometry& geometry() const { return m_geometry; }
    int pixels() const { return m_geometry.width * m_geometry.height; }
    // Samples of pixel i: [begin(i), end(i)) of samples(), each of length step(i).
    std::size_t begin(int i) const { return m_first[std::size_t(i)]; }
    std::size_t end(int i) const { return m_first[std::size_t(i) + 1]; }
    double step(int i) const { return m_step[std::size_t(i)]; }
    const std::vector<Sample>& samples() const { return m_samples; }
    std::size_t strideR() const { return m_strideR; }
    std::size_t strideZ() const { return m_strideZ; }
    double stepCells() const { return m_stepCells; }
    std::size_t cells() const { return std::size_t(m_nr) * std::size_t(m_nz); }
    // Whether this plan was built for these map dimensions and this g.
    bool fits(const Nebula& nebula) const;

private:
    ImageGeometry m_geometry;
    int m_nr, m_nz;
    double m_radius, m_halfHeight, m_g, m_stepCells;
    std::size_t m_strideR = 1, m_strideZ = 1;
    std::vector<Sample> m_samples;
    std::vector<std::size_t> m_first;
    std::vector<double> m_step;
};

struct LossAndGradient;

// The emission-only image (paper 001 eq. 4 and 5) is linear in the map: image = P m with P a
// sparse matrix over pixels and map cells, P[pixel, cell] the sum over the pixel's ray samples
// of the cell's bilinear weight times the step, the plan's samples merged by cell. An
// evaluation is then one product and one transposed product instead of a march.
class ProjectionMatrix {
public:
    explicit ProjectionMatrix(const RayPlan& plan);
    int pixels() const { return int(m_row.size()) - 1; }
    std::size_t cells() const { return m_cells; }
    // P m (k_e = 1).
    std::vector<double> apply(const std::vector<double>& map) const;
    // Σ_pixels P[pixel, c]² per cell: the diagonal of PᵀP, for preconditioning.
    std::vector<double> diagonal() const;
    // The loss Σ w (k P m - t)² / 2 of the emission-only image of `map` scaled by k, and its
    // gradient with respect to the map (gradient.gas) and k (gradient.emissionScale).
    LossAndGradient lossAndGradient(const Map& map, double k, const std::vector<double>& target,
                                    const std::vector<double>& weights) const;

private:
    std::size_t m_cells = 0;
    int m_width = 0;
    std::vector<std::size_t> m_row;
    std::vector<std::uint32_t> m_cell;
    std::vector<float> m_weight;
};

// τ* = S d over a map's cells as a sparse matrix: starDepth()'s midpoint rule along each radial
// line, equal cells merged. It depends on the map's dimensions only, so an optimization builds
// it once for all its evaluations (and angle trials) instead of marching every radial line twice
// per evaluation.
class StarDepthOperator {
public:
    StarDepthOperator(int nr, int nz, double radius, double halfHeight, double stepCells);
    bool fits(const Map& m) const;
    std::vector<double> apply(const std::vector<double>& dust) const;
    // gDust += Sᵀ gDepth.
    void adjoint(const std::vector<double>& gDepth, std::vector<double>& gDust) const;

private:
    int m_nr, m_nz;
    double m_radius, m_halfHeight;
    std::vector<std::size_t> m_row;  // compressed rows: row c is [m_row[c], m_row[c + 1])
    std::vector<std::uint32_t> m_cell;
    std::vector<double> m_weight;
};

// The rendered image (row-major, top row first), width x height values.
std::vector<double> renderImage(const Nebula& nebula, const ImageGeometry& geometry,
                                ModelTerms terms, const MarchOptions& options = {});
// With a plan (and for the full model optionally τ*'s operator, built for the same step).
std::vector<double> renderImage(const Nebula& nebula, const RayPlan& plan, ModelTerms terms,
                                const StarDepthOperator* depth = nullptr);

// Gradients of E = Σ_pixels w (L - target)² / 2 with respect to every map cell and scalar.
struct Gradient {
    std::vector<double> gas, dust;  // per map cell
    double emissionScale = 0.0, dustScale = 0.0, starLuminosity = 0.0;
};
struct LossAndGradient {
    ModelScalars scalars;          // the scalars used: the nebula's, or those solved for
    double loss = 0.0;             // Σ w (L - target)² / 2
    double sumSquared = 0.0;       // Σ w (L - target)², for the RMS
    double weightSum = 0.0;        // Σ w
    std::vector<double> rendered;  // the image
    Gradient gradient;
};
// target and weights: width x height values (weights: 1 to use a pixel, 0 to mask it out).
LossAndGradient lossAndGradient(const Nebula& nebula, const ImageGeometry& geometry,
                                ModelTerms terms, const std::vector<double>& target,
                                const std::vector<double>& weights,
                                const MarchOptions& options = {});
// Which of the full model's linear scalars lossAndGradient solves for exactly before it forms
// the gradient: the image is k_e G + Φ S, G the attenuated emission and S the scattered light per
// unit luminosity, neither depending on k_e or Φ, so for given maps the best k_e ≥ 1e-6 and Φ ≥ 0
// are a 2x2 weighted least-squares problem. The gradient with respect to the maps (and k_d) at
// that solution is then the gradient of the loss minimized over them (variable projection,
// Golub & Pereyra 1973, by the envelope theorem); the solved scalars' own components are zero
// up to the bounds and should be ignored.
struct LinearScalars {
    bool emissionScale = false, starLuminosity = false;
};
LossAndGradient lossAndGradient(const Nebula& nebula, const RayPlan& plan, ModelTerms terms,
                                const std::vector<double>& target,
                                const std::vector<double>& weights,
                                const StarDepthOperator* depth = nullptr,
                                LinearScalars solve = {});

}  // namespace dustdome::reconstruct
