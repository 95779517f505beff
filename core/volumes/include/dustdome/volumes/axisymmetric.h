#pragma once
// Axisymmetric volumes (paper 001 section 3, Fig. 3): a planetary nebula's gas or dust density
// given as a 2D map over (r, z) - distance from the symmetry axis and height along it - and
// rotated around the axis to fill a 3D grid. The axis is placed by the paper's two angles,
// measured against a reference view (the telescope's, for a reconstructed nebula):
//   inclination i: the angle between the axis and the line of sight toward the viewer;
//                  i = 90 deg puts the axis in the image plane (the paper's initial guess),
//                  i = 0 points it at the viewer;
//   orientation o: the axis' rotation in the image plane, from the image's up direction,
//                  counterclockwise as the viewer sees the sky.
// With L the line of sight (viewer -> nebula), U the image's up and R = L x U the viewer's right,
//   axis = cos(i) (-L) + sin(i) (cos(o) U - sin(o) R).
// The defaults, L = -Z and U = +Y, view the nebula as a camera at +Z looking down -Z sees it:
// i = 90, o = 0 gives the axis +Y; o = 90 turns it to -X (the viewer's left).
#include "dustdome/volumes/grid.h"

#include <string>
#include <vector>

namespace dustdome::volumes {

struct AxisymmetricMap {
    int nr = 0;                 // cells along r, from the axis outward
    int nz = 0;                 // cells along z, from -halfHeight to +halfHeight
    double radius = 1.0;        // r extent (pc): r in [0, radius]
    double halfHeight = 1.0;    // z extent (pc): z in [-halfHeight, halfHeight]
    std::vector<float> values;  // nr * nz values, r fastest: values[ir + nr * iz]

    // Throws dustdome::Error naming `what` for bad dimensions, extents or values (NaN, negative).
    void validate(const std::string& what) const;
    // Bilinear between cell centres, clamped to the edge cells inside the map (so the value on the
    // axis is the first column's), zero for r > radius or |z| > halfHeight.
    double sample(double r, double z) const;
};

struct AxisymmetricPlacement {
    glm::dvec3 center{0.0};  // the nebula's centre on the axis (pc), where z = 0
    double inclinationDeg = 90.0;
    double orientationDeg = 0.0;
    glm::dvec3 lineOfSight{0.0, 0.0, -1.0};  // viewer -> nebula
    glm::dvec3 up{0.0, 1.0, 0.0};            // the image's up; must not be parallel to it

    // The unit symmetry axis (the direction of +z in the map). Throws dustdome::Error if
    // lineOfSight and up are parallel or zero, or an angle is not finite.
    glm::dvec3 axis() const;
};

// Samples the rotated map at every voxel centre of a grid of `dims` in `box`.
Grid<float> revolveMap(const AxisymmetricMap& map, const AxisymmetricPlacement& placement,
                       const GridDims& dims, const Box& box, const MemoryBudget& budget,
                       const std::string& what);

// An emission grid from a gas density map: each voxel's RGB emission per parsec is the revolved
// density times `rgbPerUnitDensity`.
EmissionGrid revolveEmission(const AxisymmetricMap& gas, const AxisymmetricPlacement& placement,
                             const glm::vec3& rgbPerUnitDensity, const GridDims& dims,
                             const Box& box, const MemoryBudget& budget);

}  // namespace dustdome::volumes
