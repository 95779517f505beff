#include "dustdome/fisheye/domemaster_rays.h"

#include <glm/matrix.hpp>

#include <cmath>
#include <numbers>

namespace dustdome::fisheye_shaders {
std::span<const EmbeddedFile> embeddedFiles();  // fisheye/shaders, embedded by CMake
}

namespace dustdome::fisheye {

bool DomemasterRays::direction(double u, double v, glm::dvec3& local) const {
    return domeDirection(m_spec, {u, -v}, local);
}

bool DomemasterRays::directionPastEdge(double u, double v, glm::dvec3& local) const {
    return domeDirectionPastRim(m_spec, {u, -v}, local);
}

bool DomemasterRays::hasRay(double u, double v) const {
    // domemaster_mapping.glsl's domeDirection: no ray where |uv| > 1.
    return !(std::sqrt(u * u + v * v) > 1.0);
}

bool DomemasterRays::project(const glm::dvec3& local, double& u, double& v) const {
    glm::dvec2 uv;
    if (!domePoint(m_spec, local, uv)) return false;
    u = uv.x;
    v = -uv.y;
    return true;
}

double DomemasterRays::solidAngleDensity(double u, double v) const {
    return domeSolidAngleDensity(m_spec, {u, -v});
}

std::span<const EmbeddedFile> DomemasterRays::shaderFiles() const {
    return fisheye_shaders::embeddedFiles();
}

glm::vec4 DomemasterRays::shaderParameters() const {
    return {float(0.5 * m_spec.fovDegrees * std::numbers::pi / 180.0), float(m_spec.rimFeather),
            0.0f, 0.0f};
}

render::View domemasterView(const render::RenderCamera& camera, const DomemasterSpec& spec) {
    spec.validate();
    render::View view;
    view.camera = camera;
    view.rays = std::make_shared<DomemasterRays>(spec);
    view.rayBasis = camera.orientation * glm::transpose(domeFromCamera(spec));
    view.width = view.height = spec.size;
    view.region = {0, 0, spec.size, spec.size};
    return view;
}

}  // namespace dustdome::fisheye
