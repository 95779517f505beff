#include "dustdome/fisheye/domemaster.h"

#include "dustdome/base/error.h"

#include <glm/geometric.hpp>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>

// The mapping itself, shared with the GPU (fisheye/shaders/fisheye/domemaster_mapping.glsl).
namespace dustdome::fisheye::mapping {
using std::clamp;
using std::cos;
using std::sin;
using std::sqrt;
#include "fisheye/domemaster_mapping.glsl"
}  // namespace dustdome::fisheye::mapping

namespace dustdome::fisheye {

namespace {
constexpr double k_degree = std::numbers::pi / 180.0;
double halfFov(const DomemasterSpec& spec) { return 0.5 * spec.fovDegrees * k_degree; }
}  // namespace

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
    glm::dvec3 d;
    if (!mapping::domeDirection(mapping::domeNormalizedPoint(p, spec.size), halfFov(spec), d))
        return std::nullopt;
    return d;
}

std::optional<glm::dvec2> domeToImage(const DomemasterSpec& spec, glm::dvec3 d) {
    const double len = glm::length(d);
    if (!(len > 0.0)) return std::nullopt;
    glm::dvec2 uv;
    if (!mapping::domePoint(d / len, halfFov(spec), uv)) return std::nullopt;
    return mapping::domeImagePoint(uv, spec.size);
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
    return mapping::domeRimAlpha(p, spec.size, spec.rimFeather);
}

double domeSolidAngleDensity(const DomemasterSpec& spec, glm::dvec2 uv) {
    return mapping::domeSolidAngleDensity(glm::length(uv), halfFov(spec));
}

bool domeDirection(const DomemasterSpec& spec, glm::dvec2 uv, glm::dvec3& direction) {
    return mapping::domeDirection(uv, halfFov(spec), direction);
}

bool domeDirectionPastRim(const DomemasterSpec& spec, glm::dvec2 uv, glm::dvec3& direction) {
    return mapping::domeDirectionPastRim(uv, halfFov(spec), direction);
}

bool domePoint(const DomemasterSpec& spec, const glm::dvec3& direction, glm::dvec2& uv) {
    return mapping::domePoint(glm::normalize(direction), halfFov(spec), uv);
}

int fullResolutionFaceSize(const DomemasterSpec& spec) {
    // Centre of the master: N / FOV pixels per radian; centre of a face: W / 2 per radian.
    const double pixelsPerRadian = spec.size / (spec.fovDegrees * k_degree);
    // A very narrow field would need more than any GL texture holds (and more than an int):
    // clamped to k_maxFaceSize; such views should set the face size themselves.
    return int(std::min(std::ceil(2.0 * pixelsPerRadian), double(k_maxFaceSize)));
}

}  // namespace dustdome::fisheye
