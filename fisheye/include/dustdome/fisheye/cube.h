#pragma once
// Cube maps in dome space: the cube conventions are image::CubeMap's (GL's); this adds which
// texels a domemaster needs.
#include "dustdome/image/cube_map.h"

#include <array>

namespace dustdome::fisheye {

using image::CubeFace;
using image::CubeMap;
using image::cubeFaceName;
using image::directionToFace;
using image::FacePoint;
using image::faceToDirection;
using image::k_cubeFaces;
using FaceRect = image::PixelRect;

// For each face, the texels that a domemaster of the given field of view samples (with a
// one-texel margin for bilinear filtering): the top face and the upper halves of the four sides
// for 180°, every face for 360°. Faces are size x size texels.
std::array<FaceRect, 6> neededFaceRects(double fovDegrees, int size);

}  // namespace dustdome::fisheye
