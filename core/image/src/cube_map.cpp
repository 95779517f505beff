#include "dustdome/image/cube_map.h"

#include "dustdome/base/check.h"

#include <glm/common.hpp>
#include <glm/geometric.hpp>

#include <algorithm>
#include <cmath>

namespace dustdome::image {

const char* cubeFaceName(CubeFace f) {
    static const char* names[] = {"+x", "-x", "+y", "-y", "+z", "-z"};
    return names[int(f)];
}

// OpenGL 4.5 core §8.13 Table 8.19: per face the major axis m and (s_c, t_c); then
// s = (s_c/|m| + 1)/2, t = (t_c/|m| + 1)/2.
FacePoint directionToFace(glm::dvec3 d) {
    const double ax = std::abs(d.x), ay = std::abs(d.y), az = std::abs(d.z);
    CubeFace f;
    double sc, tc, ma;
    if (ax >= ay && ax >= az) {
        ma = ax;
        f = d.x >= 0 ? CubeFace::PosX : CubeFace::NegX;
        sc = d.x >= 0 ? -d.z : d.z;
        tc = -d.y;
    } else if (ay >= az) {
        ma = ay;
        f = d.y >= 0 ? CubeFace::PosY : CubeFace::NegY;
        sc = d.x;
        tc = d.y >= 0 ? d.z : -d.z;
    } else {
        ma = az;
        f = d.z >= 0 ? CubeFace::PosZ : CubeFace::NegZ;
        sc = d.z >= 0 ? d.x : -d.x;
        tc = -d.y;
    }
    if (!(ma > 0.0)) return {CubeFace::PosY, {0.5, 0.5}};  // the zero vector: any point
    return {f, {0.5 * (sc / ma + 1.0), 0.5 * (tc / ma + 1.0)}};
}

glm::dvec3 faceToDirection(CubeFace face, glm::dvec2 st) {
    const double sc = 2.0 * st.x - 1.0, tc = 2.0 * st.y - 1.0;
    switch (face) {
        case CubeFace::PosX: return {1.0, -tc, -sc};
        case CubeFace::NegX: return {-1.0, -tc, sc};
        case CubeFace::PosY: return {sc, 1.0, tc};
        case CubeFace::NegY: return {sc, -1.0, -tc};
        case CubeFace::PosZ: return {sc, -tc, 1.0};
        case CubeFace::NegZ: return {-sc, -tc, -1.0};
    }
    DD_CHECK_MSG(false, "bad CubeFace");
}

CubeMap::CubeMap(int faceSize, std::vector<std::string> channels) : size(faceSize) {
    for (auto& f : faces) f = image::Image(faceSize, faceSize, channels);
}

void CubeMap::sample(glm::dvec3 d, float* out) const {
    const FacePoint p = directionToFace(d);
    const std::size_t channels = faces[0].channelCount();
    // Texel space: texel (x, y) has its centre at ((x + 0.5)/size, (y + 0.5)/size).
    const double x = p.st.x * size - 0.5, y = p.st.y * size - 0.5;
    const int x0 = int(std::floor(x)), y0 = int(std::floor(y));
    const double fx = x - x0, fy = y - y0;
    for (std::size_t c = 0; c < channels; ++c) out[c] = 0.0f;
    for (int dy = 0; dy <= 1; ++dy)
        for (int dx = 0; dx <= 1; ++dx) {
            const double w = (dx ? fx : 1 - fx) * (dy ? fy : 1 - fy);
            if (w == 0.0) continue;
            int tx = x0 + dx, ty = y0 + dy;
            const image::Image* img = &face(p.face);
            if (tx < 0 || ty < 0 || tx >= size || ty >= size) {
                // Beyond the edge: the adjacent face's texel across the shared edge, with the same
                // index along the edge (as GL_TEXTURE_CUBE_MAP_SEAMLESS, GL 4.5 §8.13.1). Step a
                // hair across the edge from the edge point and let directionToFace find it;
                // reprojecting the extrapolated texel centre instead would slide along the edge.
                const glm::dvec2 outside((tx + 0.5) / size, (ty + 0.5) / size);
                const glm::dvec2 onEdge = glm::clamp(outside, 0.0, 1.0);
                const glm::dvec3 e = faceToDirection(p.face, onEdge);
                const glm::dvec3 dir = e + 1e-7 * (faceToDirection(p.face, outside) - e);
                const FacePoint q = directionToFace(dir);
                img = &face(q.face);
                tx = std::clamp(int(std::floor(q.st.x * size)), 0, size - 1);
                ty = std::clamp(int(std::floor(q.st.y * size)), 0, size - 1);
            }
            for (std::size_t c = 0; c < channels; ++c) out[c] += float(w) * img->at(tx, ty, c);
        }
}

}  // namespace dustdome::image
