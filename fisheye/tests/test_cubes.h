#pragma once
// Synthetic cube maps for the fisheye tests (CPU and GPU).
#include "dustdome/fisheye/cube.h"

#include <glm/geometric.hpp>

namespace dustdome::fisheye::testing {

// A cube map whose texels hold f(direction of the texel centre).
template <class F>
CubeMap cubeOf(int size, F f) {
    CubeMap cube(size, {"R", "G", "B"});
    for (CubeFace face : k_cubeFaces)
        for (int y = 0; y < size; ++y)
            for (int x = 0; x < size; ++x) {
                const glm::dvec3 d =
                    glm::normalize(faceToDirection(face, {(x + 0.5) / size, (y + 0.5) / size}));
                const glm::dvec3 v = f(d);
                for (int c = 0; c < 3; ++c) cube.face(face).at(x, y, std::size_t(c)) = float(v[c]);
            }
    return cube;
}

}  // namespace dustdome::fisheye::testing
