#include "lit_volume.h"

#include "march_shared.h"

#include "dustdome/base/minimize.h"
#include "dustdome/render/channel_table.h"
#include "dustdome/render/multiple_scattering.h"

#include <glm/geometric.hpp>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <numbers>

namespace dustdome::render {

LitScales litScales(const RenderScene& scene, int level, StarPass pass, double maxStoredRatio, double beta,
                    double step) {
    const volumes::DustGrid& dust = scene.dust->level(level);
    const double R = march::k_voxelSphereRadius * dust.voxelLength();
    // Ĵ' ≤ Σ Φ_c/(4π) · max(1/r²) · max(T/τ (1 + β k τ)), with max(1/r²) = 3/R² (starInverseSquare) and the
    // extinctions at most 1.
    double flux = 0.0;
    for (int s = pass.first; s < pass.first + pass.count; ++s) {
        const optics::Rgb& phi = scene.stars[std::size_t(s)].luminosity;
        flux += std::max({phi.r, phi.g, phi.b}) / (4.0 * std::numbers::pi);
    }
    double bound = flux * march::starInverseSquare(0.0, R) * maxStoredRatio;
    if (pass.first == 0 && scene.multipleScattering) {
        // The multiple scattering's part (bake.comp): k_c m_c (1 + β τ_c) litMultipleFactor, with
        // m_c ≤ its largest value (MultipleScattering::maxSource) and the factor at most
        // e^{−κ(R − h/2)} = e^{−c τ_c}, c = (R − h/2)/(a l) (emissionStepWeight ≤ h):
        // (1 + β τ) e^{−c τ} peaks at 1 (c ≥ β) or (β/c) e^{c/β − 1} (0 < c < β). A step longer
        // than the voxel sphere's diameter (c ≤ 0) is bounded at the densest voxel's τ.
        const RenderOptics& o = scene.optics;
        const double a = std::max(o.albedo, march::k_minAlbedo), l = dust.voxelLength();
        const double k[3] = {o.extinctionRatio.r, o.extinctionRatio.g, o.extinctionRatio.b};
        const double c = (R - 0.5 * step) / (a * l);
        double densest = 0.0;
        if (!(c > 0.0))
            for (float v : dust.values()) densest = std::max(densest, o.densityScale * double(v) * l);
        for (std::size_t ch = 0; ch < 3; ++ch) {
            const double tauMax = k[ch] * densest;
            const double peak = c >= beta ? 1.0
                                : c > 0.0 ? beta / c * std::exp(c / beta - 1.0)
                                          : (1.0 + beta * tauMax) * std::exp(-c * tauMax);
            bound = std::max(bound, flux * march::starInverseSquare(0.0, R) * maxStoredRatio +
                                        k[ch] * scene.multipleScattering->maxSource[ch] * peak);
        }
    }
    LitScales s;
    if (bound > 0.0 && std::isfinite(bound)) s.logScale = float(std::log(bound));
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

double maxStoredRatio(const ChannelTable& ct, double beta, const std::array<double, 3>& k) {
    double ratio = 0.0;
    for (int row = 1; row < ct.rows; ++row) {  // row 0 is τ_V = 0; row 1 also stands for the thin limit
        const double tauV = row * ct.step;
        for (int bin = 0; bin < ct.muBins; ++bin)
            for (std::size_t c = 0; c < 3; ++c)
                ratio = std::max(ratio, double(ct.rgba[(std::size_t(row) * std::size_t(ct.muBins) + std::size_t(bin)) * 4 + c]) /
                                            tauV * (1.0 + beta * k[c] * tauV));
    }
    return ratio;
}

double maxStoredRatio(const optics::ScatteringTable& table, double beta, const std::array<double, 3>& k) {
    // T_c(τ_V)/τ_V = k_c S(τ)/τ at the table's τ = k_c τ_V, and β k_c τ_V = β τ.
    const double kMax = std::max({k[0], k[1], k[2]});
    double ratio = 0.0;
    for (int row = 0; row < table.grid().tauCount; ++row) {
        const double tau = table.grid().tau(row);
        if (!(tau > 0.0)) continue;
        for (int bin = 0; bin < table.grid().muBins; ++bin)
            ratio = std::max(ratio, kMax * table.value(row, bin) / tau * (1.0 + beta * tau));
    }
    return ratio;
}

double litStarZone(const volumes::DustGrid& level, const MarchSettings& settings) {
    return settings.litStarZoneVoxels.value_or(march::k_litStarZoneVoxels) * level.voxelLength();
}

double litCameraZone(const volumes::DustGrid& level, const MarchSettings& settings) {
    return settings.litCameraZoneVoxels.value_or(march::k_litCameraZoneVoxels) * level.voxelLength();
}

double litSaturationSlope(const optics::ScatteringTable& table) {
    // f(τ) = scattered fraction / τ at the rows with τ > 0; f_0 its thin limit (the first such
    // row). The residual of log f − log f_0 + log(1 + β τ) in least squares, minimized over
    // β ≥ 0 by golden-section search (it is unimodal in β for a saturating f).
    std::vector<std::pair<double, double>> rows;  // (τ, log f)
    for (int row = 0; row < table.grid().tauCount; ++row) {
        const double tau = table.grid().tau(row), f = table.scatteredFraction(row);
        if (tau > 0.0 && f > 0.0) rows.emplace_back(tau, std::log(f / tau));
    }
    if (rows.size() < 2) return 0.0;
    const double f0 = rows.front().second;
    auto residual = [&](double beta) {
        double r = 0.0;
        for (const auto& [tau, logf] : rows) {
            const double e = logf - f0 + std::log1p(beta * tau);
            r += e * e;
        }
        return r;
    };
    return goldenSectionMinimum(residual, 0.0, 100.0, 1e-12);
}

}  // namespace dustdome::render
