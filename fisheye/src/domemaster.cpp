#include "dustdome/fisheye/domemaster.h"

#include "dustdome/base/error.h"

#include <glm/geometric.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>

namespace dustdome::fisheye {

namespace {
constexpr double k_degree = std::numbers::pi / 180.0;
}

void DomemasterSpec::validate() const {
    if (size <= 0) throw Error("dome.size must be positive (got " + std::to_string(size) + ")");
    if (!(fovDegrees > 0.0 && fovDegrees <= 360.0))
        throw Error("dome.fov must be in (0, 360] degrees (got " + std::to_string(fovDegrees) + ")");
    if (!(tiltDegrees >= -90.0 && tiltDegrees <= 90.0))
        throw Error("dome.tilt must be in [-90, 90] degrees (got " + std::to_string(tiltDegrees) + ")");
    if (!(rimFeather >= 0.0))
        throw Error("dome.rim_feather must be >= 0 pixels (got " + std::to_string(rimFeather) + ")");
}

std::optional<glm::dvec3> imageToDome(const DomemasterSpec& spec, glm::dvec2 p) {
    // Normalized coordinates: u to the right, v up, the circle of radius 1 touching the edges.
    const double half = 0.5 * spec.size;
    const double u = (p.x - half) / half;
    const double v = (half - p.y) / half;
    const double r = std::sqrt(u * u + v * v);
    if (r > 1.0) return std::nullopt;
    const double theta = r * 0.5 * spec.fovDegrees * k_degree;  // equidistant: θ = r · FOV/2
    const double s = std::sin(theta);
    // Right is +x, the front (bottom of the image, v < 0) is -z: in-plane direction (u, 0, v)/r.
    if (r == 0.0) return glm::dvec3(0.0, 1.0, 0.0);
    return glm::dvec3(s * u / r, std::cos(theta), s * v / r);
}

std::optional<glm::dvec2> domeToImage(const DomemasterSpec& spec, glm::dvec3 d) {
    const double len = glm::length(d);
    if (!(len > 0.0)) return std::nullopt;
    d /= len;
    const double planar = std::hypot(d.x, d.z);
    const double theta = std::atan2(planar, d.y);  // angle from the zenith, stable everywhere
    const double r = theta / (0.5 * spec.fovDegrees * k_degree);
    if (r > 1.0 + 1e-12) return std::nullopt;
    double u = 0.0, v = -r;  // the nadir (planar = 0, θ = π) goes to the bottom point
    if (planar > 0.0) {
        u = r * d.x / planar;
        v = r * d.z / planar;
    }
    const double half = 0.5 * spec.size;
    return glm::dvec2(half + u * half, half - v * half);
}

glm::dmat3 domeFromCamera(const DomemasterSpec& spec) {
    // The camera looks along -z (camera-local). Its forward direction must appear at elevation
    // t on the front meridian: dome = R_x(t) · camera, where R_x(t) turns -z up toward +y.
    const double t = spec.tiltDegrees * k_degree;
    const double c = std::cos(t), s = std::sin(t);
    // Columns: the images of camera x, y, z in dome space.
    return glm::dmat3(glm::dvec3(1, 0, 0), glm::dvec3(0, c, s), glm::dvec3(0, -s, c));
}

double rimAlpha(const DomemasterSpec& spec, glm::dvec2 p) {
    const double half = 0.5 * spec.size;
    const double distance = glm::length(p - glm::dvec2(half));  // pixels from the centre
    if (distance > half) return 0.0;
    if (spec.rimFeather <= 0.0) return 1.0;
    // A smoothstep from the rim inward over rimFeather pixels.
    const double x = std::clamp((half - distance) / spec.rimFeather, 0.0, 1.0);
    return x * x * (3.0 - 2.0 * x);
}

int fullResolutionFaceSize(const DomemasterSpec& spec) {
    // Centre of the master: N / FOV pixels per radian; centre of a face: W / 2 per radian.
    const double pixelsPerRadian = spec.size / (spec.fovDegrees * k_degree);
    // A very narrow field would need more than any GL texture holds (and more than an int):
    // clamped to k_maxFaceSize; such views should set the face size themselves.
    return int(std::min(std::ceil(2.0 * pixelsPerRadian), double(k_maxFaceSize)));
}

}  // namespace dustdome::fisheye
