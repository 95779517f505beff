#include "dustdome/optics/phase_function.h"

#include "dustdome/base/format.h"
#include "dustdome/base/error.h"
#include "dustdome/base/hash.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

namespace dustdome::optics {

namespace {
std::string fmtFixed4(double v) {
    char buf[40];
    std::snprintf(buf, sizeof buf, "%.4f", v);
    return buf;
}
}  // namespace

// ---- Henyey-Greenstein -------------------------------------------------------------------------

HenyeyGreenstein::HenyeyGreenstein(double g) : m_g(g) {
    if (!std::isfinite(g) || !(std::fabs(g) < 1.0))
        throw Error("anisotropy g " + exactNumber(g) +
                    " must be strictly between -1 and 1 (|g| = 1 is a delta function)");
    m_small = std::fabs(g) < k_smallG;
    m_oneMinusG2 = 1.0 - g * g;
    m_oneMinusG = 1.0 - g;
    m_onePlusG2 = 1.0 + g * g;
    m_twoG = 2.0 * g;
    m_inv2G = m_small ? 0.0 : 1.0 / (2.0 * g);
}

// 1 + g² − 2gμ as a sum of non-negative terms, (1 − g)² + 2g(1 − μ) for g ≥ 0 and
// (1 + g)² − 2g(1 + μ) for g < 0: no cancellation as |g| → 1 at μ = ±1 (the extremes suite found
// g = ±(1 − 1e-9) giving Inf and NaN).
double HenyeyGreenstein::denominator(double mu) const {
    return m_g >= 0.0 ? m_oneMinusG * m_oneMinusG + m_twoG * (1.0 - mu)
                      : (1.0 + m_g) * (1.0 + m_g) - m_twoG * (1.0 + mu);
}

double HenyeyGreenstein::pdf(double mu) const {
    if (!(mu >= -1.0 && mu <= 1.0)) return 0.0;
    // Paper 000 eq. 1.
    const double d = denominator(mu);
    return m_oneMinusG2 / (2.0 * d * std::sqrt(d));
}

double HenyeyGreenstein::cdf(double mu) const {
    if (!(mu > -1.0)) return 0.0;
    if (mu >= 1.0) return 1.0;
    if (m_small) return (mu + 1.0) * 0.5 + 0.75 * m_g * (mu * mu - 1.0);  // first order in g
    // ∫_{−1}^{μ} eq. 1 = (1 − g²)/(2g) [(1 + g² − 2gμ)^{−1/2} − (1 + g)^{−1}].
    const double c =
        m_oneMinusG2 * m_inv2G * (1.0 / std::sqrt(denominator(mu)) - 1.0 / (1.0 + m_g));
    return std::clamp(c, 0.0, 1.0);
}

std::string HenyeyGreenstein::cacheKey() const {
    return "hg:g=" + exactNumber(m_g);
}
std::string HenyeyGreenstein::describe() const {
    return "Henyey-Greenstein g=" + shortNumber(m_g);
}

// ---- Tabulated ----------------------------------------------------------------------------------

TabulatedPhaseFunction::TabulatedPhaseFunction(std::vector<double> mu, std::vector<double> p,
                                               std::string source)
    : m_mu(std::move(mu)), m_p(std::move(p)), m_source(std::move(source)) {
    const std::string where = m_source.empty() ? "phase table" : m_source;
    if (m_mu.size() != m_p.size())
        throw Error(where + ": " + std::to_string(m_mu.size()) + " mu values but " +
                    std::to_string(m_p.size()) + " p values");
    if (m_mu.size() < 2)
        throw Error(where + ": needs at least 2 samples (mu = -1 and mu = +1), got " +
                    std::to_string(m_mu.size()));
    for (std::size_t i = 0; i < m_mu.size(); ++i) {
        if (!std::isfinite(m_mu[i]) || m_mu[i] < -1.0 || m_mu[i] > 1.0)
            throw Error(where + ": sample " + std::to_string(i + 1) + ": mu " + shortNumber(m_mu[i]) +
                        " is outside [-1, 1]");
        if (!std::isfinite(m_p[i]) || m_p[i] < 0.0)
            throw Error(where + ": sample " + std::to_string(i + 1) + ": p " + shortNumber(m_p[i]) +
                        " must be finite and non-negative");
        if (i > 0 && !(m_mu[i] > m_mu[i - 1]))
            throw Error(where + ": sample " + std::to_string(i + 1) + ": mu " + shortNumber(m_mu[i]) +
                        " does not increase (previous " + shortNumber(m_mu[i - 1]) + ")");
    }
    if (m_mu.front() != -1.0 || m_mu.back() != 1.0)
        throw Error(where + ": mu must run from exactly -1 to exactly 1 (got " +
                    shortNumber(m_mu.front()) + " to " + shortNumber(m_mu.back()) + ")");
    // Normalize: the trapezoid rule is the exact integral of the piecewise-linear p.
    double integral = 0.0;
    for (std::size_t i = 1; i < m_mu.size(); ++i)
        integral += 0.5 * (m_p[i] + m_p[i - 1]) * (m_mu[i] - m_mu[i - 1]);
    if (!(integral > 0.0)) throw Error(where + ": p is zero everywhere");
    for (double& v : m_p) v /= integral;
    m_cdf.assign(m_mu.size(), 0.0);
    double mean = 0.0;
    for (std::size_t i = 1; i < m_mu.size(); ++i) {
        const double h = m_mu[i] - m_mu[i - 1];
        m_cdf[i] = m_cdf[i - 1] + 0.5 * (m_p[i] + m_p[i - 1]) * h;
        // ∫ μ p over the segment, p linear: h/6 [p0 (2μ0 + μ1) + p1 (μ0 + 2μ1)].
        mean += h / 6.0 *
                (m_p[i - 1] * (2 * m_mu[i - 1] + m_mu[i]) + m_p[i] * (m_mu[i - 1] + 2 * m_mu[i]));
    }
    m_cdf.back() = 1.0;  // exact up to rounding
    m_meanCosine = mean;
    StableHash h;
    h.add(std::int64_t(m_mu.size()));
    for (std::size_t i = 0; i < m_mu.size(); ++i) h.add(m_mu[i]).add(m_p[i]);
    m_hash = h.hex();
}

double TabulatedPhaseFunction::pdf(double mu) const {
    if (!(mu >= -1.0 && mu <= 1.0)) return 0.0;
    const auto it = std::upper_bound(m_mu.begin(), m_mu.end(), mu);
    const std::size_t i = std::min<std::size_t>(std::size_t(it - m_mu.begin()), m_mu.size() - 1);
    const std::size_t i0 = i - 1;
    const double t = (mu - m_mu[i0]) / (m_mu[i] - m_mu[i0]);
    return m_p[i0] + t * (m_p[i] - m_p[i0]);
}

double TabulatedPhaseFunction::cdf(double mu) const {
    if (!(mu > -1.0)) return 0.0;
    if (mu >= 1.0) return 1.0;
    const auto it = std::upper_bound(m_mu.begin(), m_mu.end(), mu);
    const std::size_t i0 = std::size_t(it - m_mu.begin()) - 1;
    const double x = mu - m_mu[i0];
    const double slope = (m_p[i0 + 1] - m_p[i0]) / (m_mu[i0 + 1] - m_mu[i0]);
    return std::clamp(m_cdf[i0] + m_p[i0] * x + 0.5 * slope * x * x, 0.0, 1.0);
}

double TabulatedPhaseFunction::sample(double xi) const {
    // The segment whose CDF range holds ξ, then the exact inverse of the quadratic CDF in it:
    // p0 x + (s/2) x² = r  ⇒  x = 2r / (p0 + sqrt(p0² + 2 s r)) (the form that does not cancel).
    const auto it = std::upper_bound(m_cdf.begin(), m_cdf.end(), xi);
    std::size_t i0 = std::size_t(it - m_cdf.begin());
    i0 = i0 == 0 ? 0 : std::min(i0 - 1, m_cdf.size() - 2);
    const double h = m_mu[i0 + 1] - m_mu[i0];
    const double p0 = m_p[i0];
    const double s = (m_p[i0 + 1] - p0) / h;
    const double r = std::max(0.0, xi - m_cdf[i0]);
    const double denom = p0 + std::sqrt(std::max(0.0, p0 * p0 + 2.0 * s * r));
    const double x = denom > 0.0 ? 2.0 * r / denom : 0.0;
    return std::clamp(m_mu[i0] + std::min(x, h), -1.0, 1.0);
}

std::string TabulatedPhaseFunction::cacheKey() const {
    return "tabulated:" + m_hash;
}
std::string TabulatedPhaseFunction::describe() const {
    return "tabulated " + (m_source.empty() ? std::string("phase function") : m_source) + " (" +
           std::to_string(m_mu.size()) + " samples, g=" + fmtFixed4(m_meanCosine) + ")";
}

TabulatedPhaseFunction TabulatedPhaseFunction::load(const std::filesystem::path& path) {
    std::ifstream in(path);
    if (!in) throw Error("cannot read phase function file '" + path.string() + "'");
    const std::string file = path.string();
    std::vector<double> mu, p;
    std::vector<int> lineOf;
    std::string line;
    int lineNo = 0;
    auto parseNumber = [&](const std::string& text, std::size_t& pos, const char* what) {
        while (pos < text.size() && (text[pos] == ' ' || text[pos] == '\t' || text[pos] == ','))
            ++pos;
        const int col = int(pos) + 1;
        if (pos >= text.size())
            throw InputError({file, lineNo, col},
                             std::string("expected ") + what + " (two columns: mu p)");
        double v = 0.0;
        const char* b = text.data() + pos;
        const char* e = text.data() + text.size();
        if (*b == '+') ++b;  // from_chars does not take a leading '+'
        auto [ptr, ec] = std::from_chars(b, e, v);
        const bool endOk = ptr == e || *ptr == ' ' || *ptr == '\t' || *ptr == ',' || *ptr == '\r';
        if (ec != std::errc() || !endOk) {
            std::size_t end = pos;
            while (end < text.size() && text[end] != ' ' && text[end] != '\t' && text[end] != ',')
                ++end;
            throw InputError({file, lineNo, col}, std::string("expected ") + what + ", got '" +
                                                      text.substr(pos, end - pos) + "'");
        }
        pos = std::size_t(ptr - text.data());
        return std::pair<double, int>{v, col};
    };
    while (std::getline(in, line)) {
        ++lineNo;
        if (const auto hash = line.find('#'); hash != std::string::npos) line.erase(hash);
        if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
        std::size_t pos = 0;
        const auto [m, mcol] = parseNumber(line, pos, "a number for mu");
        const auto [v, pcol] = parseNumber(line, pos, "a number for p");
        while (pos < line.size() && (line[pos] == ' ' || line[pos] == '\t' || line[pos] == '\r'))
            ++pos;
        if (pos < line.size())
            throw InputError({file, lineNo, int(pos) + 1},
                             "unexpected third column (two columns: mu p)");
        if (!(m >= -1.0 && m <= 1.0))
            throw InputError({file, lineNo, mcol}, "mu " + shortNumber(m) + " is outside [-1, 1]");
        if (!std::isfinite(v) || v < 0.0)
            throw InputError({file, lineNo, pcol},
                             "p " + shortNumber(v) + " must be finite and non-negative");
        if (!mu.empty() && !(m > mu.back()))
            throw InputError({file, lineNo, mcol}, "mu " + shortNumber(m) +
                                                       " does not increase (previous line " +
                                                       std::to_string(lineOf.back()) + " has " +
                                                       shortNumber(mu.back()) + ")");
        mu.push_back(m);
        p.push_back(v);
        lineOf.push_back(lineNo);
    }
    if (mu.size() < 2)
        throw InputError({file, 0, 0}, "needs at least 2 samples (mu = -1 and mu = +1), got " +
                                           std::to_string(mu.size()));
    if (mu.front() != -1.0)
        throw InputError({file, lineOf.front(), 1},
                         "the first mu must be exactly -1, got " + shortNumber(mu.front()));
    if (mu.back() != 1.0)
        throw InputError({file, lineOf.back(), 1},
                         "the last mu must be exactly 1, got " + shortNumber(mu.back()));
    bool anyPositive = false;
    for (double v : p) anyPositive = anyPositive || v > 0.0;
    if (!anyPositive) throw InputError({file, 0, 0}, "p is zero everywhere");
    return TabulatedPhaseFunction(std::move(mu), std::move(p), file);
}

std::shared_ptr<const PhaseFunction> makePhaseFunction(double g,
                                                       const std::filesystem::path& tableFile) {
    if (!tableFile.empty())
        return std::make_shared<TabulatedPhaseFunction>(TabulatedPhaseFunction::load(tableFile));
    return std::make_shared<HenyeyGreenstein>(g);
}

}  // namespace dustdome::optics
