#include "lit_volume.h"

#include "march_shared.h"

#include <glm/geometric.hpp>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <numbers>

namespace dustdome::render {

LitScales litScales(const RenderScene& scene, int level, StarPass pass, double maxTableRatio, double maxDust) {
    const volumes::DustGrid& dust = scene.dust->level(level);
    const RenderOptics& o = scene.optics;
    const double R = march::k_voxelSphereRadius * dust.voxelLength();
    // Ĵ ≤ Σ Φ_c/(4π) · max(1/r²) · max(T/τ), with max(1/r²) = 3/R² (starInverseSquare) and the
    // extinctions at most 1.
    double flux = 0.0;
    for (int s = pass.first; s < pass.first + pass.count; ++s) {
        const optics::Rgb& phi = scene.stars[std::size_t(s)].luminosity;
        flux += std::max({phi.r, phi.g, phi.b}) / (4.0 * std::numbers::pi);
    }
    const double bound = flux * march::starInverseSquare(0.0, R) * maxTableRatio;
    const double sigmaBound = maxDust * o.densityScale;
    LitScales s;
    if (bound > 0.0 && std::isfinite(bound)) s.logScale = float(std::log(bound));
    if (sigmaBound > 0.0 && std::isfinite(sigmaBound))
        s.sigma = std::max(float(sigmaBound / march::k_litHalfRange), 1e-30f);
    return s;
}

volumes::DustGrid occupancyGrid(const volumes::DustGrid& dust, int k) {
    const volumes::GridDims& n = dust.dims();
    const volumes::GridDims b{(n.nx + k - 1) / k, (n.ny + k - 1) / k, (n.nz + k - 1) / k};
    volumes::Box box = dust.box();
    box.size = dust.voxelSize() * glm::dvec3(b.nx * k, b.ny * k, b.nz * k);
    volumes::DustGrid occ(b, box, volumes::MemoryBudget::system(), "occupancy");
    for (int bz = 0; bz < b.nz; ++bz)
        for (int by = 0; by < b.ny; ++by)
            for (int bx = 0; bx < b.nx; ++bx) {
                float m = 0.0f;
                for (int z = std::max(0, bz * k - 1); z < std::min(n.nz, bz * k + k + 1); ++z)
                    for (int y = std::max(0, by * k - 1); y < std::min(n.ny, by * k + k + 1); ++y)
                        for (int x = std::max(0, bx * k - 1); x < std::min(n.nx, bx * k + k + 1); ++x)
                            m = std::max(m, dust.at(x, y, z));
                occ.at(bx, by, bz) = m;
            }
    volumes::DustGrid dilated = occ;
    for (int bz = 0; bz < b.nz; ++bz)
        for (int by = 0; by < b.ny; ++by)
            for (int bx = 0; bx < b.nx; ++bx) {
                float m = 0.0f;
                for (int z = std::max(0, bz - 1); z <= std::min(b.nz - 1, bz + 1); ++z)
                    for (int y = std::max(0, by - 1); y <= std::min(b.ny - 1, by + 1); ++y)
                        for (int x = std::max(0, bx - 1); x <= std::min(b.nx - 1, bx + 1); ++x)
                            m = std::max(m, occ.at(x, y, z));
                dilated.at(bx, by, bz) = m;
            }
    return dilated;
}

double litStarZone(const volumes::DustGrid& level) {
    return march::k_litStarZoneVoxels * level.voxelLength();
}
double litCameraZone(const volumes::DustGrid& level) {
    return march::k_litCameraZoneVoxels * level.voxelLength();
}

double litDenseDust(const RenderScene& scene, int level) {
    const double perDust = scene.optics.densityScale * scene.dust->level(level).voxelLength();
    return perDust > 0.0 ? march::k_litDenseVoxelDepth / perDust : std::numeric_limits<double>::infinity();
}

std::vector<std::uint32_t> exactZoneBlocks(const volumes::DustGrid& level, int blockEdge,
                                           const std::vector<RenderStar>& stars, int starsPerPass) {
    const volumes::GridDims& n = level.dims();
    const int bx = (n.nx + blockEdge - 1) / blockEdge, by = (n.ny + blockEdge - 1) / blockEdge,
              bz = (n.nz + blockEdge - 1) / blockEdge;
    std::vector<std::uint32_t> bits(std::size_t(bx) * std::size_t(by) * std::size_t(bz), 0u);
    const glm::dvec3 block = level.voxelSize() * double(blockEdge);
    const glm::dvec3 origin = level.box().origin;
    // A little more than the zone: the march's float positions may be off by an ulp.
    const double zone = litStarZone(level) * (1.0 + 1e-4) + 1e-9;
    for (std::size_t s = 0; s < stars.size(); ++s) {
        const std::uint32_t bit = litPassBit(int(s) / starsPerPass);
        const glm::dvec3 p = stars[s].position;
        // The blocks whose 3³ neighbourhood the zone's sphere reaches: within one block of the
        // blocks it touches.
        const glm::ivec3 lo = glm::ivec3(glm::floor((p - zone - origin) / block)) - 1;
        const glm::ivec3 hi = glm::ivec3(glm::floor((p + zone - origin) / block)) + 1;
        for (int z = std::max(lo.z, 0); z <= std::min(hi.z, bz - 1); ++z)
            for (int y = std::max(lo.y, 0); y <= std::min(hi.y, by - 1); ++y)
                for (int x = std::max(lo.x, 0); x <= std::min(hi.x, bx - 1); ++x) {
                    // The neighbourhood's box against the sphere.
                    const glm::dvec3 a = origin + glm::dvec3(x - 1, y - 1, z - 1) * block;
                    const glm::dvec3 b = origin + glm::dvec3(x + 2, y + 2, z + 2) * block;
                    const glm::dvec3 nearest = glm::clamp(p, a, b);
                    if (glm::length(nearest - p) <= zone)
                        bits[std::size_t(x) + std::size_t(bx) * (std::size_t(y) + std::size_t(by) * std::size_t(z))] |= bit;
                }
    }
    return bits;
}

}  // namespace dustdome::render
