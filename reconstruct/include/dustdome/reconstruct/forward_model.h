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

// The rendered image (row-major, top row first), width x height values.
std::vector<double> renderImage(const Nebula& nebula, const ImageGeometry& geometry,
                                ModelTerms terms, const MarchOptions& options = {});

// Gradients of E = Σ_pixels w (L - target)² / 2 with respect to every map cell and scalar.
struct Gradient {
    std::vector<double> gas, dust;  // per map cell
    double emissionScale = 0.0, dustScale = 0.0, starLuminosity = 0.0;
};
struct LossAndGradient {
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

}  // namespace dustdome::reconstruct
