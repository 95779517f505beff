#pragma once
// The domemaster: a square fisheye frame of the dome (IMERSA / fulldome practice, DESIGN.md
// "Conventions"): the circle touches the frame's edges, equidistant (angular) mapping
// θ = r · FOV/2 with r the distance from the centre in units of the circle's radius, the zenith
// at the centre, the front of the dome at the bottom of the image, left and right as a viewer at
// the dome centre facing front sees them (not mirrored). Pixels outside the circle are black
// with alpha 0.
//
// Dome space: x to the viewer's right, y to the zenith, -z to the front of the dome (the same
// handedness and the same "look along -z" as the camera-local frame). The camera's forward
// direction appears on the front meridian at elevation `tilt`; with tilt 0 dome space is camera
// space, with tilt t it is camera space rotated by t about x.
#include <glm/mat3x3.hpp>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include <optional>

namespace dustdome::fisheye {

struct DomemasterSpec {
    int size = 1024;            // pixels along each edge of the square frame
    double fovDegrees = 180.0;  // full field of view across the circle, up to 360
    double tiltDegrees = 0.0;   // elevation at which the camera's forward direction appears
    double rimFeather = 0.0;    // width of a soft edge inside the circle, in pixels (0: hard)

    void validate() const;  // throws dustdome::Error naming the bad field
};

// The mapping is written once for the CPU and the GPU: fisheye/shaders/fisheye/domemaster_mapping.glsl.
//
// Image coordinates are continuous: (0,0) is the top-left corner of the frame, (size,size) the
// bottom-right; pixel (i,j) covers [i,i+1) x [j,j+1), so its centre is (i+0.5, j+0.5).

// The dome-space unit direction seen at image point p, or nothing outside the circle.
std::optional<glm::dvec3> imageToDome(const DomemasterSpec& spec, glm::dvec2 p);

// The image point where a dome-space direction appears, or nothing when it lies beyond FOV/2
// from the zenith. For FOV 360 the nadir maps to the whole rim; it returns the bottom point.
std::optional<glm::dvec2> domeToImage(const DomemasterSpec& spec, glm::dvec3 direction);

// The same mapping in normalized coordinates uv (u right, v up, the circle of radius 1), as the
// ray-caster's domemaster views use it (fisheye/domemaster_rays.h): the dome-space direction at
// uv (false outside the circle), its inverse for any non-zero direction (false beyond FOV/2), and
// the solid angle per unit of normalized area, dΩ / (du dv).
bool domeDirection(const DomemasterSpec& spec, glm::dvec2 uv, glm::dvec3& direction);
// The mapping continued past the circle (r > 1) while θ ≤ 180°, for sums that the rim cuts.
bool domeDirectionPastRim(const DomemasterSpec& spec, glm::dvec2 uv, glm::dvec3& direction);
bool domePoint(const DomemasterSpec& spec, const glm::dvec3& direction, glm::dvec2& uv);
double domeSolidAngleDensity(const DomemasterSpec& spec, glm::dvec2 uv);

// Camera-local ↔ dome space for the spec's tilt: dome = domeFromCamera(spec) * camera.
glm::dmat3 domeFromCamera(const DomemasterSpec& spec);

// Coverage of a pixel by the circle with the optional feathered rim, in [0, 1]: the alpha.
double rimAlpha(const DomemasterSpec& spec, glm::dvec2 p);

// The cube-face size that keeps full resolution everywhere: a 180° master of N pixels has
// N/π pixels per radian at its centre, a cube face of W pixels W/2 per radian at its centre,
// so W ≥ 2N/π (DESIGN.md; about 2608 for 4K). Scaled by FOV/180° for other fields of view;
// at most k_maxFaceSize.
inline constexpr int k_maxFaceSize = 16384;
int fullResolutionFaceSize(const DomemasterSpec& spec);

}  // namespace dustdome::fisheye
