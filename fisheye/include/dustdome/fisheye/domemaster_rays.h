#pragma once
// A domemaster ray-cast directly (DomePath::Direct of the frame pipeline), without cube faces:
// the ray-caster's view whose rays are the domemaster's mapping (domemaster.h), handed to it as
// a render::RayGenerator so that the projection is written once, in fisheye/ (issue 17 item 2):
// on the CPU fisheye::domeDirection and its inverse, on the GPU
// shaders/fisheye/domemaster_rays.glsl, both from shaders/fisheye/domemaster_mapping.glsl.
#include "dustdome/fisheye/domemaster.h"
#include "dustdome/render/view.h"

namespace dustdome::fisheye {

class DomemasterRays : public render::RayGenerator {
public:
    explicit DomemasterRays(const DomemasterSpec& spec) : m_spec(spec) {}

    // (u, v) is the view's normalized point (v down); the mapping's v is up.
    bool direction(double u, double v, glm::dvec3& local) const override;
    bool directionPastEdge(double u, double v, glm::dvec3& local) const override;
    bool hasRay(double u, double v) const override;  // inside the circle, as direction() tests
    bool project(const glm::dvec3& local, double& u, double& v) const override;
    double solidAngleDensity(double u, double v) const override;
    std::string_view shaderName() const override { return "fisheye/domemaster_rays.glsl"; }
    std::span<const EmbeddedFile> shaderFiles() const override;
    glm::vec4 shaderParameters() const override;  // x: FOV/2 in radians, y: rim feather (px)

private:
    DomemasterSpec m_spec;
};

// A spec.size² domemaster seen from `camera`: dome space turned to the camera-local frame by the
// spec's tilt (the inverse of domeFromCamera), then to world by the camera orientation. Its
// pixel (x, y) shows what imageToDome(spec, (x + 0.5, y + 0.5)) gives.
render::View domemasterView(const render::RenderCamera& camera, const DomemasterSpec& spec);

}  // namespace dustdome::fisheye
