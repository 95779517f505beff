#include "dustdome/render/channel_table.h"

#include "dustdome/base/error.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

namespace dustdome::render {

double ChannelTable::value(double tauV, int bin, int channel) const {
    const double y = std::clamp(tauV / step, 0.0, double(rows - 1));
    const int j = std::min(int(y), rows - 2 < 0 ? 0 : rows - 2);
    const double f = rows > 1 ? y - j : 0.0;
    auto at = [&](int row) {
        return double(rgba[(std::size_t(row) * std::size_t(muBins) + std::size_t(bin)) * 4 + std::size_t(channel)]);
    };
    return rows > 1 ? (1.0 - f) * at(j) + f * at(j + 1) : at(0);
}

double ChannelTable::lookup(double tauV, double mu, int channel) const {
    if (!(tauV > 0.0)) return 0.0;  // also NaN, as ScatteringTable::lookup
    if (std::isnan(mu)) mu = 0.0;
    // Bin centres at integers, on the table's μ grid (optics/table_mu.glsl).
    const double x = optics::tableMuCoordinate(std::clamp(mu, -1.0, 1.0), muEdgeGap) * muBins - 0.5;
    if (x <= 0.0) return value(tauV, 0, channel);
    if (x >= muBins - 1) return value(tauV, muBins - 1, channel);
    const int b = int(x);
    const double f = x - b;
    return (1.0 - f) * value(tauV, b, channel) + f * value(tauV, b + 1, channel);
}

optics::ScatteringTable standardErrorTable(const optics::ScatteringTable& table) {
    const optics::TableGrid& g = table.grid();
    std::vector<float> sigma(g.size(), 0.0f);
    // One photon's weight in bin b is S ∝ 1/Δμ_b (S = B/(2πΔμ_b)/(2R/l)): the bins are not equally
    // wide (optics/table_mu.glsl), so the smallest σ is taken as a tally, σ Δμ, and given back to
    // each empty bin in its own units.
    std::vector<double> width(std::size_t(g.muBins));
    for (int b = 0; b < g.muBins; ++b) width[std::size_t(b)] = g.muBinWidth(b);
    for (int i = 0; i < g.tauCount; ++i) {
        double smallest = 0.0;
        for (int b = 0; b < g.muBins; ++b) {
            const double se = table.standardError(i, b) * width[std::size_t(b)];
            if (se > 0.0 && (smallest == 0.0 || se < smallest)) smallest = se;
        }
        for (int b = 0; b < g.muBins; ++b) {
            const double se = table.standardError(i, b);
            sigma[std::size_t(i) * std::size_t(g.muBins) + std::size_t(b)] =
                float(se > 0.0 ? se : smallest / width[std::size_t(b)]);
        }
    }
    return optics::ScatteringTable(g, std::move(sigma), std::vector<float>(g.size(), 0.0f));
}

ChannelTable makeChannelTable(const optics::ScatteringTable& table, const std::array<double, 3>& k,
                              int maxRows, int subdivision) {
    for (double kc : k)
        if (!(kc > 0.0) || !std::isfinite(kc))
            throw Error("scattering table: extinction ratio " + std::to_string(kc) + " must be positive and finite");
    if (maxRows < 2) throw Error("scattering table: at least 2 rows are needed, not " + std::to_string(maxRows));
    const optics::TableGrid& g = table.grid();
    const double kMin = std::min({k[0], k[1], k[2]}), kMax = std::max({k[0], k[1], k[2]});
    // Channel c has nodes at τ_V = τ_i / k_c (τ_i = τ_min + i h) and a kink at τ_V = 0 (lookup's
    // thin limit is linear below τ_min); the finest spacing is h / k_max. Beyond τ_max / k_min
    // every channel is at the source's last row.
    // A one-row table's only kink is at τ_min (its thin limit ends): 16 source "rows" below it.
    const double h = g.tauCount > 1 ? (g.tauMax - g.tauMin) / (g.tauCount - 1) : std::max(g.tauMin, 1e-3) / 16.0;
    const double top = std::max(g.tauMax, g.tauMin) / kMin;
    ChannelTable out;
    out.muBins = g.muBins;
    out.muEdgeGap = g.muEdgeGap;
    const double wanted = std::ceil(top / (h / (kMax * std::max(1, subdivision))));
    out.rows = int(std::clamp(wanted + 1.0, 2.0, double(maxRows)));
    out.step = top > 0.0 ? top / (out.rows - 1) : 1.0;
    out.rgba.assign(std::size_t(out.rows) * std::size_t(g.muBins) * 4, 0.0f);
    std::vector<double> centre(std::size_t(g.muBins));  // each a bisection (TableGrid::muCentre)
    for (int b = 0; b < g.muBins; ++b) centre[std::size_t(b)] = g.muCentre(b);
    // Rows in parallel (about 1.5 million lookups for the default table: the preview rebuilds it
    // whenever R_V changes).
    tbb::parallel_for(0, out.rows, [&](int j) {
        for (int b = 0; b < g.muBins; ++b)
            for (std::size_t c = 0; c < 3; ++c) {
                // The last row is the saturation, lookup's last row (above τ_max, so that rounding
                // or a one-row table cannot land in the thin-limit branch).
                const double tau = j == out.rows - 1 ? std::max(g.tauMax, g.tauMin) + 1.0 : k[c] * j * out.step;
                out.rgba[(std::size_t(j) * std::size_t(g.muBins) + std::size_t(b)) * 4 + c] =
                    float(table.lookup(tau, centre[std::size_t(b)]));
            }
    });
    double largest = 0.0;
    for (float v : table.values()) largest = std::max(largest, std::abs(double(v)));
    // The error's extremes are at the source's nodes (see the header).
    const optics::ScatteringTable sigma = standardErrorTable(table);
    for (std::size_t c = 0; c < 3; ++c)
        for (int i = 0; i < g.tauCount; ++i) {
            const double tauV = g.tau(i) / k[c];
            for (int b = 0; b < g.muBins; ++b) {
                const double err = std::abs(out.value(tauV, b, int(c)) - table.lookup(g.tau(i), centre[std::size_t(b)]));
                out.maxError = std::max(out.maxError, largest > 0.0 ? err / largest : 0.0);
                // An entry without any standard error (a row no photon reached) counts as infinitely many.
                const double se = sigma.value(i, b);
                if (err > 0.0)
                    out.maxErrorInStandardErrors = std::max(out.maxErrorInStandardErrors,
                                                            se > 0.0 ? err / se : std::numeric_limits<double>::infinity());
            }
        }
    return out;
}

}  // namespace dustdome::render
