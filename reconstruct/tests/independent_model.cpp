#include "independent_model.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <numbers>

namespace dustdome::reconstruct::testset {

namespace {

constexpr double k_pi = std::numbers::pi;

double square(double x) { return x * x; }

// Smoothly 1 below `edge` and 0 a little above it (a logistic step of width w).
double below(double x, double edge, double w) { return 1.0 / (1.0 + std::exp((x - edge) / w)); }

// No dust within about 0.12 of the star: planetary nebulae have an inner cavity, and dust at the
// star itself would make the scattered light of eq. 2 diverge as 1/ρ².
double cavity(double rho) { return 1.0 - std::exp(-std::pow(rho / 0.12, 4)); }

// Henyey & Greenstein (1941), normalized over μ ∈ [-1, 1] (paper 000 eq. 1).
double henyeyGreenstein(double mu, double g) {
    return (1.0 - g * g) / (2.0 * std::pow(1.0 + g * g - 2.0 * g * mu, 1.5));
}

// τ*(r, z) = ∫_0^ρ d along the radial line from the star: a table over ρ ∈ [0, 1] and the angle
// θ ∈ [0, π] from the +z axis, each line integrated outward by the trapezoidal rule, read
// bilinearly.
class StarDepthTable {
public:
    StarDepthTable(const std::function<double(double, double)>& dust) {
        m_values.resize(std::size_t(k_rho) * std::size_t(k_theta));
        tbb::parallel_for(0, k_theta, [&](int t) {
            const double theta = k_pi * t / (k_theta - 1);
            const double sr = std::sin(theta), cz = std::cos(theta);
            double tau = 0.0, previous = dust(0.0, 0.0);
            m_values[std::size_t(t) * k_rho] = 0.0;
            for (int k = 1; k < k_rho; ++k) {
                const double rho = double(k) / (k_rho - 1);
                const double d = dust(rho * sr, rho * cz);
                tau += 0.5 * (previous + d) / (k_rho - 1);
                previous = d;
                m_values[std::size_t(t) * k_rho + std::size_t(k)] = tau;
            }
        });
    }
    double operator()(double r, double z) const {
        const double u = std::min(std::hypot(r, z), 1.0) * (k_rho - 1);
        const double v = std::atan2(r, z) / k_pi * (k_theta - 1);
        const int i = std::min(int(u), k_rho - 2), j = std::min(int(v), k_theta - 2);
        const double fu = u - i, fv = v - j;
        const auto at = [&](int a, int b) {
            return m_values[std::size_t(b) * k_rho + std::size_t(a)];
        };
        return (1 - fu) * (1 - fv) * at(i, j) + fu * (1 - fv) * at(i + 1, j) +
               (1 - fu) * fv * at(i, j + 1) + fu * fv * at(i + 1, j + 1);
    }

private:
    static constexpr int k_rho = 2049, k_theta = 1441;
    std::vector<double> m_values;
};

}  // namespace

std::vector<Shape> shapes() {
    std::vector<Shape> out;
    {
        // A thin hourglass shell, pinched at the waist (R = 0.2) and 0.8 along the axis,
        // brighter toward the poles, some dust mixed with its gas, and a dense dusty torus at the
        // waist (paper 001 section 2.1: dust "in the equatorial region ... as well as mixed with
        // the ionized gas").
        const auto shell = [](double r, double z) {
            const double rho = std::hypot(r, z), c2 = rho > 0.0 ? z * z / (rho * rho) : 0.0;
            const double radius = 0.2 + 0.6 * c2 * c2;
            return std::exp(-square((rho - radius) / 0.07)) * (0.5 + 0.5 * c2);
        };
        out.push_back(
            {"hourglass",
             [shell](double r, double z) {
                 return shell(r, z) + 0.08 * std::exp(-square(std::hypot(r, z) / 0.2));
             },
             [shell](double r, double z) {
                 const double rho = std::hypot(r, z);
                 return cavity(rho) * (2.5 * std::exp(-square((r - 0.24) / 0.06) - square(z / 0.07)) +
                                       0.15 * shell(r, z));
             },
             2.0});
    }
    {
        // An equatorial ring, open bipolar lobes (walls flaring from the ring to r = 0.6 at
        // |z| = 0.62, no caps), two polar knots on the axis at |z| = 0.8, and a flared dust disk
        // (scale height 0.02 + 0.15 r) with a little dust in the lobe walls.
        const auto lobes = [](double r, double z) {
            const double az = std::abs(z);
            const double wall = 0.22 + 0.38 * std::pow(std::min(az, 0.8) / 0.62, 0.7);
            return 0.45 * std::exp(-square((r - wall) / 0.05)) * below(az, 0.6, 0.03);
        };
        out.push_back(
            {"ring_lobes",
             [lobes](double r, double z) {
                 const double ring = std::exp(-square((r - 0.22) / 0.05) - square(z / 0.05));
                 const double knots = std::exp(-(r * r + square(std::abs(z) - 0.8)) / 0.0036);
                 return ring + lobes(r, z) + knots;
             },
             [lobes](double r, double z) {
                 const double rho = std::hypot(r, z), h = 0.02 + 0.15 * r;
                 return cavity(rho) * (2.0 * std::exp(-r / 0.25) * std::exp(-square(z / h)) *
                                           below(r, 0.7, 0.03) +
                                       0.1 * lobes(r, z));
             },
             3.0});
    }
    {
        // An open cylindrical shell (the barrel of the Ring Nebula's model) of radius 0.33 and
        // half-length 0.42, faint diffuse gas inside, and a dusty belt round its waist.
        const auto wall = [](double r, double z) {
            return std::exp(-square((r - 0.33) / 0.06)) * below(std::abs(z), 0.42, 0.03);
        };
        out.push_back(
            {"barrel",
             [wall](double r, double z) {
                 return wall(r, z) + 0.12 * std::exp(-(r * r + z * z) / 0.09);
             },
             [wall](double r, double z) {
                 const double rho = std::hypot(r, z);
                 return cavity(rho) *
                        (1.5 * std::exp(-square((r - 0.36) / 0.06) - square(z / 0.12)) +
                         0.1 * wall(r, z));
             },
             2.0});
    }
    return out;
}

double Thermal::relativeEmission(double rho) const {
    // Planck's B_λ ∝ 1 / (exp(hc/λkT) - 1) at fixed λ; hc/k = 14387.77 µm K.
    const double t = temperatureK * std::pow(std::max(rho, 1e-3) / 0.3, exponent);
    const double x = 14387.77 / (wavelengthMicron * t), x1 = 14387.77 / (wavelengthMicron * temperatureK);
    return std::expm1(x1) / std::expm1(x);
}

Images observe(const Shape& shape, const View& view, int size, double albedo, double g,
               const Thermal& thermal) {
    const double i = view.inclinationDeg * k_pi / 180.0, o = view.orientationDeg * k_pi / 180.0;
    // The axis: cos(i) toward the camera (+Z) plus sin(i) along position angle o in the sky.
    const double ax = -std::sin(i) * std::sin(o), ay = std::sin(i) * std::cos(o),
                 az = std::cos(i);
    const StarDepthTable starDepth(shape.dust);
    const double pixel = 2.0 / size, h = pixel / 4.0;
    Images out;
    out.size = size;
    out.radio.assign(std::size_t(size) * std::size_t(size), 0.0);
    out.visible = out.infrared = out.radio;
    tbb::parallel_for(0, size, [&](int y) {
        for (int x = 0; x < size; ++x) {
            const double X = (x + 0.5 - size / 2.0) * pixel, Y = -(y + 0.5 - size / 2.0) * pixel;
            const double b2 = 1.0 - X * X - Y * Y;  // the unit sphere holds the nebula
            if (b2 <= 0.0) continue;
            const double zmax = std::sqrt(b2);
            const int n = std::max(2, int(std::ceil(2.0 * zmax / h)));
            const double ds = 2.0 * zmax / n;
            double radio = 0.0, visible = 0.0, infrared = 0.0, tau = 0.0, previousDust = 0.0;
            for (int k = 0; k <= n; ++k) {
                // From the camera's side (Z = zmax) down to Z = -zmax.
                const double Z = zmax - k * ds;
                const double z = X * ax + Y * ay + Z * az;
                const double rho2 = X * X + Y * Y + Z * Z;
                const double r = std::sqrt(std::max(0.0, rho2 - z * z));
                const double gas = shape.gas(r, z), dust = shape.dust(r, z);
                if (k > 0) tau += 0.5 * (previousDust + dust) * ds / albedo;
                previousDust = dust;
                double source = gas;
                if (dust > 0.0 && rho2 > 0.0) {
                    const double mu = Z / std::sqrt(rho2);
                    source += dust * henyeyGreenstein(mu, g) / (2.0 * k_pi) *
                              shape.starLuminosity / (4.0 * k_pi * rho2) *
                              std::exp(-starDepth(r, z) / albedo);
                }
                const double weight = (k == 0 || k == n) ? 0.5 * ds : ds;
                radio += weight * gas;
                visible += weight * std::exp(-tau) * source;
                if (dust > 0.0) infrared += weight * dust * thermal.relativeEmission(std::sqrt(rho2));
            }
            out.radio[std::size_t(y) * std::size_t(size) + std::size_t(x)] = radio;
            out.visible[std::size_t(y) * std::size_t(size) + std::size_t(x)] = visible;
            out.infrared[std::size_t(y) * std::size_t(size) + std::size_t(x)] = infrared;
        }
    });
    return out;
}

}  // namespace dustdome::reconstruct::testset
