#include "dustdome/fisheye/cube.h"

#include <glm/geometric.hpp>

#include <algorithm>
#include <cmath>

namespace dustdome::fisheye {

std::array<FaceRect, 6> neededFaceRects(double fovDegrees, int size) {
    // A texel is needed when a sample inside the cap (θ ≤ FOV/2 from the zenith, +y) falls within
    // one texel of it. Scan a grid of points on each face, take the bounding box of those in the
    // cap, and widen it by the grid spacing plus the one-texel bilinear footprint.
    const double cosMax = std::cos(0.5 * fovDegrees * 3.14159265358979323846 / 180.0);
    const int grid = std::min(size, 512);
    std::array<FaceRect, 6> rects{};
    for (CubeFace f : k_cubeFaces) {
        double s0 = 2, t0 = 2, s1 = -1, t1 = -1;
        for (int j = 0; j <= grid; ++j)
            for (int i = 0; i <= grid; ++i) {
                const glm::dvec2 st(double(i) / grid, double(j) / grid);
                const glm::dvec3 d = glm::normalize(faceToDirection(f, st));
                if (d.y < cosMax - 1e-12) continue;
                s0 = std::min(s0, st.x), s1 = std::max(s1, st.x);
                t0 = std::min(t0, st.y), t1 = std::max(t1, st.y);
            }
        FaceRect& r = rects[std::size_t(f)];
        if (s1 < s0) continue;  // nothing of this face is seen
        const double pad = 1.0 / grid;
        r.x0 = std::max(0, int(std::floor((s0 - pad) * size)) - 1);
        r.y0 = std::max(0, int(std::floor((t0 - pad) * size)) - 1);
        r.x1 = std::min(size, int(std::ceil((s1 + pad) * size)) + 1);
        r.y1 = std::min(size, int(std::ceil((t1 + pad) * size)) + 1);
    }
    return rects;
}

}  // namespace dustdome::fisheye
