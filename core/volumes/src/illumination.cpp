// The star-depth sweep (illumination.h).
//
// Work in voxel-centre coordinates (voxel (i, j, k)'s centre is the point (i, j, k)), with the
// star at s. Let K(c) = max_a |c_a - s_a| be a voxel's Chebyshev distance from the star and a its
// dominant axis (the axis attaining K; ties go to the lowest axis). The segment from s to c
// crosses the lattice plane one step back toward the star along a, c_a -+ 1, at
//     p = s + (c - s) * (K - 1) / K,
// where the depth is interpolated bilinearly from the four voxels of that plane around p. Those
// voxels are strictly nearer the star in the Chebyshev sense (their a-distance is K - 1, their
// other coordinates lie between s and c, rounded toward c at most to c's own coordinate), so
// processing planes in increasing K makes every depth available when it is needed; voxels of
// equal K never depend on each other and run in parallel. Then
//     tau(c) = tau(p) + (sigma(p) + sigma(c)) / 2 * |c - p|           (trapezoid rule)
// with sigma the grid's trilinear sample and |c - p| the physical length. That is paper 001's 2D
// pre-computation (section 4, Fig. 10: "all dust density values on the line from the central
// star to the texel are accumulated") carried to 3D, each line reusing the depth of its prefix.
//
// What is interpolated is not tau but the mean depth per parsec along the segment inside the box,
// m = tau / L, with L the segment's length inside the box, known exactly. tau = sigma * L itself
// has a cone tip at the star, kinks along the shadows of the box's edges and steep gradients for
// segments that graze a face (L changes fast there); m has none of these, and for uniform dust it
// is constant, so the sweep is exact there whatever the star's position. tau(p) = m(p) * L(p).
// Error: each step interpolates m bilinearly, an O(h^2) error, and about N steps sum to O(h):
// first order in the voxel size (tested against the brute-force ray march, rayMarchStarDepth).
// Voxels with K < 2, whose segments are too short for that, are integrated directly.
//
// Stars outside the box or in its margin (the half voxel between the outermost voxel centres and
// the box's faces): a segment from the star to a voxel centre enters the convex box at most once.
// If p lies outside the box, the segment from the star to p runs entirely outside it, so tau(p) =
// 0 exactly, and c's depth is the integral from the entry point to c (under two voxels long). If
// p lies in the margin, m is interpolated with the plane's indices clamped to the edge voxels, as
// the sampler clamps sigma there.
#include "dustdome/volumes/illumination.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <glm/common.hpp>
#include <glm/geometric.hpp>

#include <algorithm>
#include <cmath>
#include <vector>

namespace dustdome::volumes {
namespace {

// Bilinear weights below this are treated as zero: they arise only where p falls (up to rounding)
// on a lattice line, and skipping them keeps a point from reading a neighbour of equal K.
constexpr double k_tinyWeight = 1e-7;
// Samples per voxel length for the direct integration near the star.
constexpr double k_nearSamplesPerVoxel = 16.0;
// Samples per voxel length for the direct integration from where a segment enters the box.
constexpr double k_entrySamplesPerVoxel = 4.0;

// floor/ceil of a coordinate as an int within [lo, hi], safe for a star far outside the box.
int clampedInt(double v, int lo, int hi) {
    return static_cast<int>(std::clamp(v, static_cast<double>(lo), static_cast<double>(hi)));
}

class Sweep {
public:
    Sweep(const DustGrid& dust, const glm::dvec3& star, DepthGrid& out)
        : m_dust(dust),
          m_n{dust.dims().nx, dust.dims().ny, dust.dims().nz},
          m_e(dust.voxelSize()),
          m_s(dust.toVoxelCoords(star)),
          m_star(star),
          m_out(out) {
        for (int a = 0; a < 3; ++a)
            m_starOutside = m_starOutside || m_s[a] < -0.5 || m_s[a] > m_n[a] - 0.5;
    }

    void run() {
        near();
        // Planes of the lattice, by their distance from the star.
        struct Plane {
            double k;
            int axis, index;
        };
        std::vector<Plane> planes;
        for (int a = 0; a < 3; ++a)
            for (int i = 0; i < m_n[a]; ++i) {
                const double k = std::abs(i - m_s[a]);
                if (k >= 2.0) planes.push_back({k, a, i});
            }
        std::sort(planes.begin(), planes.end(), [](const Plane& x, const Plane& y) {
            return x.k < y.k ||
                   (x.k == y.k && (x.axis < y.axis || (x.axis == y.axis && x.index < y.index)));
        });
        // Planes of equal K are independent; planes are processed in order, each in parallel.
        for (const Plane& p : planes) plane(p.axis, p.index, p.k);
        finish();
    }

private:
    double sigmaAt(const int c[3]) const {
        return static_cast<double>(m_dust.at(c[0], c[1], c[2]));
    }
    glm::dvec3 world(const glm::dvec3& u) const { return m_dust.box().origin + (u + 0.5) * m_e; }
    double length(const glm::dvec3& du) const { return glm::length(du * m_e); }
    // The physical length inside the box of the segment from the star to u (u inside the box).
    double insideLength(const glm::dvec3& u) const {
        const glm::dvec3 d = u - m_s;
        double t0 = 0.0;
        if (m_starOutside)
            for (int a = 0; a < 3; ++a)
                if (d[a] != 0.0)
                    t0 = std::max(t0,
                                  std::min((-0.5 - m_s[a]) / d[a], (m_n[a] - 0.5 - m_s[a]) / d[a]));
        return (1.0 - std::min(t0, 1.0)) * length(d);
    }

    // During the sweep the output holds m = tau / L, the quantity interpolated; finish()
    // multiplies by L.
    void store(const int c[3], const glm::dvec3& cu, double tau) {
        const double l = insideLength(cu);
        m_out.at(c[0], c[1], c[2]) = static_cast<float>(l > 0.0 ? tau / l : 0.0);
    }
    void finish() {
        tbb::parallel_for(tbb::blocked_range<int>(0, m_n[2]),
                          [&](const tbb::blocked_range<int>& r) {
                              for (int k = r.begin(); k != r.end(); ++k)
                                  for (int j = 0; j < m_n[1]; ++j)
                                      for (int i = 0; i < m_n[0]; ++i) {
                                          float& v = m_out.at(i, j, k);
                                          v = static_cast<float>(static_cast<double>(v) *
                                                                 insideLength(glm::dvec3(i, j, k)));
                                      }
                          });
    }

    // Direct integration for the voxels with K < 2.
    void near() {
        int lo[3], hi[3];
        for (int a = 0; a < 3; ++a) {
            lo[a] = clampedInt(std::floor(m_s[a] - 2.0), 0, m_n[a]);
            hi[a] = clampedInt(std::ceil(m_s[a] + 2.0), -1, m_n[a] - 1);
        }
        for (int k = lo[2]; k <= hi[2]; ++k)
            for (int j = lo[1]; j <= hi[1]; ++j)
                for (int i = lo[0]; i <= hi[0]; ++i) {
                    const glm::dvec3 c(i, j, k);
                    const glm::dvec3 d = glm::abs(c - m_s);
                    if (std::max({d.x, d.y, d.z}) >= 2.0) continue;
                    const int ci[3] = {i, j, k};
                    store(ci, c, rayMarchDepth(m_dust, m_star, world(c), k_nearSamplesPerVoxel));
                }
    }

    void plane(int a, int index, double kDist) {
        const int b1 = a == 0 ? 1 : 0;
        const int b2 = a == 2 ? 1 : 2;
        const int prev = index > m_s[a] ? index - 1 : index + 1;
        const double t = (kDist - 1.0) / kDist;
        // Transverse ranges |c_b - s_b| <= K, widened by one and checked exactly per voxel.
        auto range = [&](int b, int& lo, int& hi) {
            lo = clampedInt(std::floor(m_s[b] - kDist) - 1.0, 0, m_n[b]);
            hi = clampedInt(std::ceil(m_s[b] + kDist) + 1.0, -1, m_n[b] - 1);
        };
        int lo1, hi1, lo2, hi2;
        range(b1, lo1, hi1);
        range(b2, lo2, hi2);
        if (lo1 > hi1 || lo2 > hi2) return;
        // The plane one step back lies beyond the box's face (the star is outside): p is outside.
        const bool prevOutside = prev < 0 || prev >= m_n[a];

        auto row = [&](int c2) {
            int c[3];
            c[a] = index;
            c[b2] = c2;
            const double d2 = std::abs(c2 - m_s[b2]);
            if (b2 < a ? !(d2 < kDist) : !(d2 <= kDist)) return;
            for (int c1 = lo1; c1 <= hi1; ++c1) {
                const double d1 = std::abs(c1 - m_s[b1]);
                if (b1 < a ? !(d1 < kDist) : !(d1 <= kDist)) continue;
                c[b1] = c1;
                const glm::dvec3 cu(c[0], c[1], c[2]);
                const glm::dvec3 pu = m_s + t * (cu - m_s);  // the step-back point p
                const double p1 = pu[b1], p2 = pu[b2];
                double tau;
                if (prevOutside || p1 < -0.5 || p1 > m_n[b1] - 0.5 || p2 < -0.5 ||
                    p2 > m_n[b2] - 0.5) {
                    // p outside the box (so is the star): tau(p) = 0; integrate from where the
                    // segment enters the box, less than a step before c.
                    tau = rayMarchDepth(m_dust, m_star, world(cu), k_entrySamplesPerVoxel);
                } else {
                    // m(p): bilinear on plane `prev`, indices clamped to the edge voxels.
                    const double q1 = std::clamp(p1, 0.0, m_n[b1] - 1.0);
                    const double q2 = std::clamp(p2, 0.0, m_n[b2] - 1.0);
                    const double f1 = std::floor(q1), f2 = std::floor(q2);
                    const double w1 = q1 - f1, w2 = q2 - f2;
                    const int i1 = static_cast<int>(f1), i2 = static_cast<int>(f2);
                    int q[3];
                    q[a] = prev;
                    double meanP = 0.0, sigmaP = 0.0;
                    for (int dz = 0; dz < 2; ++dz)
                        for (int dy = 0; dy < 2; ++dy) {
                            const double w = (dy ? w1 : 1.0 - w1) * (dz ? w2 : 1.0 - w2);
                            if (w < k_tinyWeight) continue;
                            q[b1] = std::min(i1 + dy, m_n[b1] - 1);
                            q[b2] = std::min(i2 + dz, m_n[b2] - 1);
                            meanP += w * static_cast<double>(m_out.at(q[0], q[1], q[2]));
                            sigmaP += w * sigmaAt(q);  // sigma(p) as the sampler clamps it
                        }
                    // Paper 001 section 4: accumulate the dust on the line from the star; here
                    // tau(p) = m(p) L(p) and the last step p -> c by the trapezoid rule.
                    tau = meanP * insideLength(pu) +
                          0.5 * (sigmaP + sigmaAt(c)) * length((cu - m_s) / kDist);
                }
                store(c, cu, tau);
            }
        };
        const int rows = hi2 - lo2 + 1;
        if (static_cast<long long>(rows) * (hi1 - lo1 + 1) < 4096) {
            for (int c2 = lo2; c2 <= hi2; ++c2) row(c2);
        } else {
            tbb::parallel_for(tbb::blocked_range<int>(lo2, hi2 + 1),
                              [&](const tbb::blocked_range<int>& r) {
                                  for (int c2 = r.begin(); c2 != r.end(); ++c2) row(c2);
                              });
        }
    }

    const DustGrid& m_dust;
    int m_n[3];
    glm::dvec3 m_e;
    glm::dvec3 m_s;
    glm::dvec3 m_star;
    DepthGrid& m_out;
    bool m_starOutside = false;
};

}  // namespace

double rayMarchDepth(const DustGrid& dust, const glm::dvec3& from, const glm::dvec3& to,
                     double samplesPerVoxel) {
    // The dust is zero outside its box: clip the segment to the box (slab method) first.
    glm::dvec3 a = from;
    const glm::dvec3 d = to - from;
    double t0 = 0.0, t1 = 1.0;
    const Box& box = dust.box();
    for (int k = 0; k < 3; ++k) {
        if (d[k] == 0.0) {
            if (from[k] < box.origin[k] || from[k] > box.origin[k] + box.size[k]) return 0.0;
            continue;
        }
        double lo = (box.origin[k] - from[k]) / d[k];
        double hi = (box.origin[k] + box.size[k] - from[k]) / d[k];
        if (lo > hi) std::swap(lo, hi);
        t0 = std::max(t0, lo);
        t1 = std::min(t1, hi);
    }
    if (!(t1 > t0)) return 0.0;
    a = from + t0 * d;
    const glm::dvec3 span = (t1 - t0) * d;
    const double length = glm::length(span);
    const glm::dvec3 e = dust.voxelSize();
    const double minEdge = std::min({e.x, e.y, e.z});
    const int steps = std::max(1, static_cast<int>(std::ceil(length / minEdge * samplesPerVoxel)));
    double sum = 0.0;
    for (int s = 0; s < steps; ++s)
        sum += static_cast<double>(dust.sample(a + span * ((s + 0.5) / steps)));
    return sum * length / steps;
}

DepthGrid computeStarDepth(const DustGrid& dust, const glm::dvec3& star,
                           const MemoryBudget& budget) {
    for (int a = 0; a < 3; ++a)
        if (!std::isfinite(star[a])) throw Error("illumination: the star's position is not finite");
    DepthGrid out(dust.dims(), dust.box(), budget, "illumination");
    Sweep(dust, star, out).run();
    return out;
}

DepthGrid rayMarchStarDepth(const DustGrid& dust, const glm::dvec3& star, double samplesPerVoxel,
                            const MemoryBudget& budget) {
    DepthGrid out(dust.dims(), dust.box(), budget, "illumination (ray march)");
    const GridDims n = dust.dims();
    tbb::parallel_for(tbb::blocked_range<int>(0, n.nz), [&](const tbb::blocked_range<int>& ks) {
        for (int k = ks.begin(); k != ks.end(); ++k)
            for (int j = 0; j < n.ny; ++j)
                for (int i = 0; i < n.nx; ++i)
                    out.at(i, j, k) = static_cast<float>(
                        rayMarchDepth(dust, star, dust.voxelCenter(i, j, k), samplesPerVoxel));
    });
    return out;
}

StarIllumination::StarIllumination(const DustPyramid& pyramid, const glm::dvec3& star,
                                   const MemoryBudget& budget)
    : m_star(star) {
    m_levels.reserve(static_cast<std::size_t>(pyramid.levelCount()));
    for (int i = 0; i < pyramid.levelCount(); ++i)
        m_levels.push_back(computeStarDepth(pyramid.level(i), star, budget));
}

}  // namespace dustdome::volumes
