#include "dustdome/volumes/axisymmetric.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <glm/geometric.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>

namespace dustdome::volumes {

void AxisymmetricMap::validate(const std::string& what) const {
    std::ostringstream s;
    if (nr <= 0 || nz <= 0)
        s << what << ": map dimensions " << nr << "x" << nz << " must be positive";
    else if (!(radius > 0.0) || !(halfHeight > 0.0) || !std::isfinite(radius) ||
             !std::isfinite(halfHeight))
        s << what << ": map radius " << radius << " and half height " << halfHeight
          << " pc must be positive and finite";
    else if (values.size() != static_cast<std::size_t>(nr) * static_cast<std::size_t>(nz))
        s << what << ": map has " << values.size() << " values, " << nr << "x" << nz << " needs "
          << static_cast<std::size_t>(nr) * static_cast<std::size_t>(nz);
    if (!s.str().empty()) throw Error(s.str());
    std::size_t bad = 0, first = 0;
    for (std::size_t i = 0; i < values.size(); ++i)
        if (!(values[i] >= 0.0f) || !std::isfinite(values[i])) {
            if (bad++ == 0) first = i;
        }
    if (bad > 0) {
        s << what << ": " << bad << " map values are negative, NaN or infinite, the first "
          << values[first] << " at cell (r " << first % static_cast<std::size_t>(nr) << ", z "
          << first / static_cast<std::size_t>(nr) << ")";
        throw Error(s.str());
    }
}

double AxisymmetricMap::sample(double r, double z) const {
    if (r < 0.0 || r > radius || z < -halfHeight || z > halfHeight) return 0.0;
    // Cell centres at ((i + 0.5) dr, -halfHeight + (j + 0.5) dz).
    const double u = std::clamp(r / radius * nr - 0.5, 0.0, nr - 1.0);
    const double v = std::clamp((z + halfHeight) / (2.0 * halfHeight) * nz - 0.5, 0.0, nz - 1.0);
    const int i0 = std::min(static_cast<int>(u), std::max(nr - 2, 0));
    const int j0 = std::min(static_cast<int>(v), std::max(nz - 2, 0));
    const int i1 = std::min(i0 + 1, nr - 1), j1 = std::min(j0 + 1, nz - 1);
    const double wu = u - i0, wv = v - j0;
    auto at = [&](int i, int j) {
        return static_cast<double>(
            values[static_cast<std::size_t>(i) +
                   static_cast<std::size_t>(nr) * static_cast<std::size_t>(j)]);
    };
    return (1.0 - wv) * ((1.0 - wu) * at(i0, j0) + wu * at(i1, j0)) +
           wv * ((1.0 - wu) * at(i0, j1) + wu * at(i1, j1));
}

glm::dvec3 AxisymmetricPlacement::axis() const {
    if (!std::isfinite(inclinationDeg) || !std::isfinite(orientationDeg))
        throw Error("axisymmetric placement: inclination and orientation must be finite");
    const double ll = glm::length(lineOfSight);
    if (!(ll > 0.0) || !std::isfinite(ll))
        throw Error("axisymmetric placement: the line of sight must be a non-zero vector");
    const glm::dvec3 L = lineOfSight / ll;
    // Gram-Schmidt: the image's up, made perpendicular to the line of sight.
    const glm::dvec3 u = up - glm::dot(up, L) * L;
    const double ul = glm::length(u);
    if (!(ul > 1e-9 * std::max(1.0, glm::length(up))))
        throw Error("axisymmetric placement: 'up' must not be parallel to the line of sight");
    const glm::dvec3 U = u / ul;
    const glm::dvec3 R = glm::cross(L, U);
    const double i = inclinationDeg * std::numbers::pi / 180.0;
    const double o = orientationDeg * std::numbers::pi / 180.0;
    // Paper 001 Fig. 3 (header comment): inclination from the line of sight, orientation in the
    // image plane.
    return std::cos(i) * -L + std::sin(i) * (std::cos(o) * U - std::sin(o) * R);
}

Grid<float> revolveMap(const AxisymmetricMap& map, const AxisymmetricPlacement& placement,
                       const GridDims& dims, const Box& box, const MemoryBudget& budget,
                       const std::string& what) {
    map.validate(what);
    const glm::dvec3 axis = placement.axis();
    Grid<float> grid(dims, box, budget, what);
    tbb::parallel_for(tbb::blocked_range<int>(0, dims.nz), [&](const tbb::blocked_range<int>& ks) {
        for (int k = ks.begin(); k != ks.end(); ++k)
            for (int j = 0; j < dims.ny; ++j)
                for (int i = 0; i < dims.nx; ++i) {
                    // Paper 001 Fig. 3: a 3D volume from rotating the 2D map around its axis.
                    const glm::dvec3 d = grid.voxelCenter(i, j, k) - placement.center;
                    const double z = glm::dot(d, axis);
                    const double r = glm::length(d - z * axis);
                    grid.at(i, j, k) = static_cast<float>(map.sample(r, z));
                }
    });
    return grid;
}

EmissionGrid revolveEmission(const AxisymmetricMap& gas, const AxisymmetricPlacement& placement,
                             const glm::vec3& rgbPerUnitDensity, const GridDims& dims,
                             const Box& box, const MemoryBudget& budget) {
    for (int c = 0; c < 3; ++c)
        if (!(rgbPerUnitDensity[c] >= 0.0f) || !std::isfinite(rgbPerUnitDensity[c]))
            throw Error("axisymmetric emission: the colour per unit density must be >= 0");
    budget.check(dims.bytes(sizeof(float) + sizeof(glm::vec3)),
                 "axisymmetric emission (" + dims.str() + ")");
    const Grid<float> density = revolveMap(gas, placement, dims, box, budget, "gas map");
    EmissionGrid out(dims, box, budget, "emission");
    for (std::size_t i = 0; i < density.values().size(); ++i)
        out.values()[i] = density.values()[i] * rgbPerUnitDensity;
    return out;
}

}  // namespace dustdome::volumes
