#pragma once
// Dense voxel grids placed in the world by a box (DESIGN.md "Conventions"; docs/volumes.md).
//
// World frame: right-handed, +Y up, lengths in parsecs. A grid of n = (nx, ny, nz) voxels fills
// the box [origin, origin + size]; voxel (i, j, k) runs along x, y, z and its centre is
// origin + (i + 0.5, j + 0.5, k + 0.5) * size / n. Storage is x-fastest: index = i + nx*(j + ny*k).
//
// Dust grids store the V-band scattering depth per parsec (tau_sct/pc), so the same nebula at any
// resolution describes the same dust (issue 5 item 2); a voxel's own depth follows from its size:
// tau_voxel = value * voxelLength(), with voxelLength() the geometric-mean edge (the cube root of
// the voxel volume). The geometric mean is the edge of the cube of equal volume, which is what the
// Monte-Carlo voxel table models (DESIGN.md "Monte-Carlo voxel table": a sphere of equal volume).
//
// Sampling is trilinear between voxel centres, clamped to the edge voxels inside the box (as a GL
// 3D texture with CLAMP_TO_EDGE does) and zero outside the box: dust and emission exist only in
// their box.
#include "dustdome/base/error.h"
#include "dustdome/base/generation.h"

#include <glm/vec3.hpp>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <new>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

namespace dustdome::volumes {

struct GridDims {
    int nx = 0, ny = 0, nz = 0;

    // nx * ny * nz, or SIZE_MAX when that does not fit (issue 18: 2^22 x 2^22 x 2^20 wrapped to
    // 0 and passed the memory budget). 0 when an edge is not positive.
    std::size_t voxelCount() const { return bytes(1); }
    // voxelCount() * bytesPerVoxel, saturating at SIZE_MAX like voxelCount().
    std::size_t bytes(std::size_t bytesPerVoxel) const {
        if (nx <= 0 || ny <= 0 || nz <= 0) return 0;
        std::size_t n = bytesPerVoxel;
        for (const int e : {nx, ny, nz})
            if (__builtin_mul_overflow(n, static_cast<std::size_t>(e), &n)) return SIZE_MAX;
        return n;
    }
    bool operator==(const GridDims&) const = default;
    std::string str() const;  // "128x128x64"
};

// An axis-aligned box in the world frame (pc).
struct Box {
    glm::dvec3 origin{0.0};  // min corner
    glm::dvec3 size{1.0};    // extent per axis, all > 0

    glm::dvec3 max() const { return origin + size; }
    glm::dvec3 center() const { return origin + 0.5 * size; }
    bool contains(const glm::dvec3& p) const {
        return p.x >= origin.x && p.y >= origin.y && p.z >= origin.z && p.x <= origin.x + size.x &&
               p.y <= origin.y + size.y && p.z <= origin.z + size.z;
    }
    bool operator==(const Box&) const = default;
    // The ray o + t d inside the box (slab method): [t0, t1] with t0 >= 0 (o may be inside);
    // false when the ray misses it. Axis-parallel rays are handled without 0 · Inf.
    bool clipRay(const glm::dvec3& o, const glm::dvec3& d, double& t0, double& t1) const;
    // Throws dustdome::Error naming `what` when a size is not positive and finite.
    void validate(const std::string& what) const;
};

// How much memory the volumes of a scene may take. Allocations larger than the budget are refused
// with a message that says what was asked for, how much it needs and how much there is, instead
// of the process being killed by the kernel half-way through a render.
class MemoryBudget {
public:
    explicit MemoryBudget(std::uint64_t bytes) : m_bytes(bytes) {}
    // The process's budget: what setSystem() set (`dustdome render --memory-budget`), else half
    // of the physical memory of this machine (the other half for the renderer, the OS and the
    // GPU driver's staging copies).
    static MemoryBudget system();
    // Sets the budget system() returns from now on, for every volume and check of this process;
    // 0 restores the default.
    static void setSystem(std::uint64_t bytes);

    std::uint64_t bytes() const { return m_bytes; }
    // Throws dustdome::Error when `bytes` > budget, e.g.
    // "volume 'density' (4096x4096x4096 float32) needs 256.0 GiB, more than the memory budget of
    //  11.7 GiB; lower the resolution or raise the budget (--memory-budget)".
    void check(std::uint64_t bytes, const std::string& what) const;

private:
    std::uint64_t m_bytes;
};

std::string formatBytes(std::uint64_t bytes);  // "1.5 GiB", "300.0 MiB", "12 B", up to EiB

// A dense grid of T (float for dust depths and illumination depths, glm::vec3 for RGB emission).
template <typename T>
class Grid {
public:
    Grid() = default;
    // Allocates n voxels of zero, after checking `budget` (throws dustdome::Error if too large).
    // `what` names the grid in messages ("density", "illumination star 2 level 1").
    Grid(GridDims dims, Box box, const MemoryBudget& budget, const std::string& what = "volume")
        : m_dims(dims), m_box(box) {
        if (dims.nx <= 0 || dims.ny <= 0 || dims.nz <= 0)
            throw Error("volume '" + what + "': dimensions " + dims.str() + " must be positive");
        box.validate("volume '" + what + "'");
        const std::string desc = "volume '" + what + "' (" + dims.str() + " " + typeName() + ")";
        budget.check(dims.bytes(sizeof(T)), desc);
        try {
            m_values.assign(dims.voxelCount(), T{});
        } catch (const std::bad_alloc&) {
            // A budget larger than this machine can give: still a message, not bad_alloc.
            throw Error(desc + " needs " + formatBytes(dims.bytes(sizeof(T))) +
                        ", which this machine could not allocate (the memory budget is " +
                        formatBytes(budget.bytes()) + ")");
        }
    }

    const GridDims& dims() const { return m_dims; }
    const Box& box() const { return m_box; }
    glm::dvec3 voxelSize() const {
        return m_box.size / glm::dvec3(m_dims.nx, m_dims.ny, m_dims.nz);
    }
    // The geometric-mean voxel edge (pc): per-voxel depth = value * voxelLength().
    double voxelLength() const {
        const glm::dvec3 e = voxelSize();
        return std::cbrt(e.x * e.y * e.z);
    }
    glm::dvec3 voxelCenter(int i, int j, int k) const {
        return m_box.origin + (glm::dvec3(i, j, k) + 0.5) * voxelSize();
    }

    std::size_t index(int i, int j, int k) const {
        return static_cast<std::size_t>(i) +
               static_cast<std::size_t>(m_dims.nx) *
                   (static_cast<std::size_t>(j) +
                    static_cast<std::size_t>(m_dims.ny) * static_cast<std::size_t>(k));
    }
    T& at(int i, int j, int k) { return m_values[index(i, j, k)]; }
    const T& at(int i, int j, int k) const { return m_values[index(i, j, k)]; }
    std::vector<T>& values() { return m_values; }
    const std::vector<T>& values() const { return m_values; }

    // Continuous voxel-centre coordinates of a world point: voxel (i, j, k)'s centre is (i, j, k).
    glm::dvec3 toVoxelCoords(const glm::dvec3& p) const {
        return (p - m_box.origin) / voxelSize() - 0.5;
    }

    // Trilinear sample at a world point; clamped to the edge voxels inside the box, T{} outside.
    T sample(const glm::dvec3& p) const {
        if (!m_box.contains(p) || m_values.empty()) return T{};
        const glm::dvec3 u = toVoxelCoords(p);
        int i0[3];
        double w[3];
        const int n[3] = {m_dims.nx, m_dims.ny, m_dims.nz};
        for (int a = 0; a < 3; ++a) {
            const double c = std::clamp(u[a], 0.0, static_cast<double>(n[a] - 1));
            i0[a] = std::min(static_cast<int>(c), std::max(n[a] - 2, 0));
            w[a] = n[a] > 1 ? c - i0[a] : 0.0;
        }
        const int i1 = std::min(i0[0] + 1, n[0] - 1);
        const int j1 = std::min(i0[1] + 1, n[1] - 1);
        const int k1 = std::min(i0[2] + 1, n[2] - 1);
        auto lerp = [](const T& a, const T& b, double t) {
            return a + (b - a) * static_cast<float>(t);
        };
        const T c00 = lerp(at(i0[0], i0[1], i0[2]), at(i1, i0[1], i0[2]), w[0]);
        const T c10 = lerp(at(i0[0], j1, i0[2]), at(i1, j1, i0[2]), w[0]);
        const T c01 = lerp(at(i0[0], i0[1], k1), at(i1, i0[1], k1), w[0]);
        const T c11 = lerp(at(i0[0], j1, k1), at(i1, j1, k1), w[0]);
        return lerp(lerp(c00, c10, w[1]), lerp(c01, c11, w[1]), w[2]);
    }

    std::uint64_t bytes() const { return m_values.size() * sizeof(T); }

    // A number that changes whenever this grid may hold other values: a new grid, a copy, an
    // assignment (base/generation.h). The GPU caches its uploads by it, not by the address.
    // Code that writes values of a grid that was already rendered calls touch().
    std::uint64_t generation() const { return m_generation.value(); }
    void touch() { m_generation.bump(); }

private:
    static const char* typeName() {
        if constexpr (std::is_same_v<T, float>)
            return "float32";
        else
            return "3 x float32";
    }

    GridDims m_dims;
    Box m_box;
    std::vector<T> m_values;
    Generation m_generation;
};

// V-band scattering depth per parsec (tau_sct/pc).
using DustGrid = Grid<float>;
// RGB emission (scene-linear B, V, R bands as blue, green, red; DESIGN.md "Channels") per parsec.
using EmissionGrid = Grid<glm::vec3>;
// V-band scattering depth from a star to each voxel centre (DESIGN.md "Illumination").
using DepthGrid = Grid<float>;

// The dust content of a grid: the volume integral of its depth per parsec, sum(value) * voxel
// volume (tau_sct * pc^2). The pyramid conserves it (pyramid.h).
double dustContent(const DustGrid& grid);

}  // namespace dustdome::volumes
