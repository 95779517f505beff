#pragma once
// Where rays go: a camera and an image. Perspective images and cube-map faces are both linear in
// the pixel's normalized coordinates: the direction through normalized image point
// (u, v) ∈ [−1, 1]² (u right, v down, pixel centres at (2(x + 0.5)/W − 1, 2(y + 0.5)/H − 1)) is
// rayBasis · (u, v, 1), so the GPU and CPU paths share one ray generation. A fisheye view (the
// domemaster's equidistant mapping, rendered directly instead of through cube faces) maps (u, v)
// at r = |(u, v)| ≤ 1 to θ = r · FOV/2 from the zenith: rayBasis · (sin θ u/r, cos θ, −sin θ v/r),
// with rayBasis the dome-to-world rotation; outside the circle there is no ray.
#include "dustdome/image/cube_map.h"

#include <glm/mat3x3.hpp>
#include <glm/vec3.hpp>

namespace dustdome::render {

struct RenderCamera {
    glm::dvec3 position{0.0};            // world, pc
    glm::dmat3 orientation{1.0};         // camera-local to world: columns are right, up, back
};

enum class Projection { Linear, Fisheye };

struct View {
    RenderCamera camera;
    Projection projection = Projection::Linear;
    // Linear: world direction = rayBasis * (u, v, 1), unnormalized. Fisheye: the dome-to-world
    // rotation (dome space: x right, y zenith, −z the front of the dome).
    glm::dmat3 rayBasis{1.0};
    double fisheyeHalfFov = 0.0;  // FOV/2 in radians (Fisheye)
    int width = 0, height = 0;
    // The pixels to render, [x0, x1) x [y0, y1); others stay black. Whole image by default.
    image::PixelRect region;

    // Whether normalized point (u, v) has a ray (false outside a fisheye's circle).
    bool hasRay(double u, double v) const;
    glm::dvec3 direction(double u, double v) const;  // normalized; needs hasRay(u, v)
    // Solid angle of the pixel at (x, y) (sr), for the stars' footprints.
    double pixelSolidAngle(int x, int y) const;
    // Where a world direction lands in normalized image coordinates, or false behind the plane.
    bool project(const glm::dvec3& worldDir, double& u, double& v) const;
};

// A perspective view: vertical field of view in degrees, square pixels.
View perspectiveView(const RenderCamera& camera, double fovYDegrees, int width, int height);

// One face of a cube map (image/cube_map.h conventions) whose axes are turned by cubeToCamera
// relative to the camera-local frame (identity: the cube's -z face looks where the camera looks;
// a dome's tilt turns it), then to world by the camera orientation.
View cubeFaceView(const RenderCamera& camera, const glm::dmat3& cubeToCamera, image::CubeFace face,
                  int size);

// A domemaster rendered directly: a size² fisheye of fovDegrees (up to 360) whose dome space is
// turned to the camera-local frame by cameraFromDome (the inverse of fisheye::domeFromCamera for
// the dome's tilt), then to world by the camera orientation. Its pixels are those of
// fisheye::imageToDome (test FisheyeView.MatchesTheDomemasterMapping).
View fisheyeView(const RenderCamera& camera, const glm::dmat3& cameraFromDome, double fovDegrees, int size);

// The same view at multires level `level`: dimensions ceil(W / 2^level), region scaled to cover.
View levelView(const View& view, int level);

}  // namespace dustdome::render
