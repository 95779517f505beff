#pragma once
// An independent forward model of paper 001 for the reconstruction's test set (issue #24): the
// radio image U' (eq. 4) and the visible image A (eq. 1 with the single scattering of eq. 2) of
// analytic axisymmetric nebulae, written from the paper without dustdome's forward model
// (forward_model.h): no maps, no bilinear cells, no midpoint rule. The densities are functions
// evaluated where each ray sample falls, rays are integrated by the trapezoidal rule at a quarter
// pixel, and the star's depth comes from a fine polar table of the analytic dust integrated
// outward from the star (paper 001 section 4, Fig. 10: the depth is a function of (r, z) only).
//
// Conventions (shared with dustdome's docs, which is what makes the comparison meaningful):
// lengths in units of half the image side; the camera at +Z looking down -Z; pixel (x, y) looks
// at X = (x + 0.5 - N/2) 2/N, Y = -(y + 0.5 - N/2) 2/N; the symmetry axis
// a = cos(i) Z + sin(i) (cos(o) Y - sin(o) X) (i from the line of sight toward the viewer, o
// counterclockwise from up, volumes/axisymmetric.h), so for i < 90° the end of the axis drawn at
// position angle o is the one nearer the viewer. Along a ray, with s toward the camera,
//   L = ∫ exp(-τ(s)) [k_e g + k_d d p(μ)/(2π) Φ/(4π ρ²) exp(-k_d τ*/a)] ds,
//   τ(s) = (k_d / a) ∫_s^camera d,   τ* = ∫_star^x d,
// with p the Henyey-Greenstein function normalized over μ ∈ [-1, 1], μ the cosine between the
// starlight's direction and the direction to the camera, ρ the distance to the star and a the
// albedo (τ_opt = τ_sct / a). k_e = k_d = 1: Φ sets the scattered light against the emission.
#include <functional>
#include <string>
#include <vector>

namespace dustdome::reconstruct::testset {

// An analytic axisymmetric nebula: gas emission and dust density (V-band scattering depth per
// unit length) over r (from the axis) and z (along it), both zero beyond ρ = 0.95 so that
// nothing is cut by the image or the map.
struct Shape {
    std::string name;
    std::function<double(double r, double z)> gas, dust;
    double starLuminosity = 1.0;  // Φ
};

// The test set's shapes: "hourglass" (a thin hourglass shell and a dusty torus), "ring_lobes" (an
// equatorial ring, open bipolar lobes without caps, polar knots and a flared dust disk: no
// closed shell anywhere) and "barrel" (an open cylindrical shell, the Ring Nebula's barrel, with
// a dusty belt and faint inner gas).
std::vector<Shape> shapes();

struct View {
    double inclinationDeg = 90.0, orientationDeg = 0.0;
};

// The dust's thermal emission for the infrared image: optically thin grains in radiative
// equilibrium with the star, T = T_1 (ρ/ρ_1)^(-2/(4+β)) with β = 1 (Draine 2011, "Physics of the
// Interstellar and Intergalactic Medium", eq. 24.19: T ∝ r^(-2/(4+β)) for grains heated by a
// star), emitting ∝ d B_λ(T) (Kirchhoff's law; the dust is transparent at 70 µm).
struct Thermal {
    double wavelengthMicron = 70.0;  // Spitzer MIPS / Herschel PACS 70 µm
    double temperatureK = 80.0;      // T_1 at ρ_1 = 0.3
    double exponent = -0.4;          // -2/(4 + β), β = 1
    // B_λ(T(ρ)) / B_λ(T_1): the emissivity relative to the dust at ρ_1.
    double relativeEmission(double rho) const;
};

struct Images {
    int size = 0;
    // U', A and the thermal infrared image I, row-major, top row first, not normalized.
    std::vector<double> radio, visible, infrared;
};

// The images of `shape` at `view`, size x size pixels, the star at the image's centre.
Images observe(const Shape& shape, const View& view, int size, double albedo = 0.6,
               double g = 0.6, const Thermal& thermal = {});

}  // namespace dustdome::reconstruct::testset
