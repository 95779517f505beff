#pragma once
// Where rays go: a camera and an image plane. Perspective images and cube-map faces are both
// linear in the pixel's normalized coordinates: the direction through normalized image point
// (u, v) ∈ [−1, 1]² (u right, v down, pixel centres at (2(x + 0.5)/W − 1, 2(y + 0.5)/H − 1)) is
// rayBasis · (u, v, 1), so the GPU and CPU paths share one ray generation.
#include "dustdome/image/cube_map.h"

#include <glm/mat3x3.hpp>
#include <glm/vec3.hpp>

namespace dustdome::render {

struct RenderCamera {
    glm::dvec3 position{0.0};            // world, pc
    glm::dmat3 orientation{1.0};         // camera-local to world: columns are right, up, back
};

struct View {
    RenderCamera camera;
    glm::dmat3 rayBasis{1.0};  // world direction = rayBasis * (u, v, 1), unnormalized
    int width = 0, height = 0;
    // The pixels to render, [x0, x1) x [y0, y1); others stay black. Whole image by default.
    image::PixelRect region;

    glm::dvec3 direction(double u, double v) const;  // normalized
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

// The same view at multires level `level`: dimensions ceil(W / 2^level), region scaled to cover.
View levelView(const View& view, int level);

}  // namespace dustdome::render
