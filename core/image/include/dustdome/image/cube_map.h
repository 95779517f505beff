#pragma once
// Cube maps with OpenGL's face conventions (OpenGL 4.5 core §8.13, Table 8.19: major axis, then
// s_c, t_c), so that a GPU path can sample them as a samplerCube and the CPU path agrees with it
// texel for texel. The renderer draws cube faces into them; fisheye/ resamples them to domemasters.
#include "dustdome/image/exr.h"

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include <array>
#include <vector>

namespace dustdome::image {

enum class CubeFace : int { PosX = 0, NegX = 1, PosY = 2, NegY = 3, PosZ = 4, NegZ = 5 };
inline constexpr std::array<CubeFace, 6> k_cubeFaces{CubeFace::PosX, CubeFace::NegX,
                                                      CubeFace::PosY, CubeFace::NegY,
                                                      CubeFace::PosZ, CubeFace::NegZ};
const char* cubeFaceName(CubeFace f);  // "+x", "-x", ...

// A point on a face: s, t in [0, 1] (s to the right, t downward in the face image, as texel
// rows are stored top row first).
struct FacePoint {
    CubeFace face;
    glm::dvec2 st;
};

// The face and face coordinates a direction hits (GL's selection rule: the largest |component|,
// ties broken x before y before z).
FacePoint directionToFace(glm::dvec3 d);
// The (unnormalized) direction through a face point.
glm::dvec3 faceToDirection(CubeFace face, glm::dvec2 st);

// A pixel rectangle [x0, x1) x [y0, y1); empty when x0 >= x1.
struct PixelRect {
    int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
    bool empty() const { return x0 >= x1 || y0 >= y1; }
    bool operator==(const PixelRect&) const = default;
    long long pixels() const { return empty() ? 0 : static_cast<long long>(x1 - x0) * (y1 - y0); }
    bool contains(int x, int y) const { return x >= x0 && y >= y0 && x < x1 && y < y1; }
};

// Six square faces of the same size and channels, indexed by CubeFace.
struct CubeMap {
    int size = 0;
    std::array<Image, 6> faces;

    CubeMap() = default;
    CubeMap(int faceSize, std::vector<std::string> channels);
    Image& face(CubeFace f) { return faces[std::size_t(f)]; }
    const Image& face(CubeFace f) const { return faces[std::size_t(f)]; }

    // Bilinear sample in direction d, seamless across face edges (as GL_TEXTURE_CUBE_MAP_SEAMLESS:
    // texels beyond an edge are read from the neighbouring face). out has channelCount() values.
    void sample(glm::dvec3 d, float* out) const;
};

}  // namespace dustdome::image
