#pragma once
// Statistics helpers for the optics tests.
#include <cmath>
#include <vector>

namespace dustdome::optics::testing {

// The chi-square critical value for df degrees of freedom at upper-tail probability given by the
// standard normal quantile z (Wilson & Hilferty 1931: (χ²/df)^{1/3} is nearly normal with mean
// 1 − 2/(9 df) and variance 2/(9 df); accurate to ~1% for df ≥ 10).
inline double chiSquareCritical(int df, double z) {
    const double v = 2.0 / (9.0 * df);
    const double c = 1.0 - v + z * std::sqrt(v);
    return df * c * c * c;
}
// z for an upper-tail probability of 1e-4: a deterministic seeded test that would fail one run
// in 10 000 if the sampler were exactly right.
inline constexpr double k_z1e4 = 3.719;

// Pearson's chi-square statistic of observed counts against expected probabilities, merging
// nothing: the tests choose bins so that every expected count is at least 20.
inline double chiSquare(const std::vector<double>& observed, const std::vector<double>& prob,
                        double n) {
    double chi2 = 0.0;
    for (std::size_t i = 0; i < observed.size(); ++i) {
        const double e = prob[i] * n;
        chi2 += (observed[i] - e) * (observed[i] - e) / e;
    }
    return chi2;
}

}  // namespace dustdome::optics::testing
