#pragma once
// Single-particle phase functions p(μ) of the scattering cosine μ = cos θ, normalized over
// μ ∈ [−1, 1] (∫ p dμ = 1, the convention of paper 000, eq. 1), sampled by inverse CDF (appendix).
// The Monte-Carlo tables (scattering_table.h) accept any of them (paper 000, section 4.1: "our
// approach can be used in conjunction with any arbitrary single-particle phase function").
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

namespace dustdome::optics {

class PhaseFunction {
public:
    virtual ~PhaseFunction() = default;

    // p(μ), ∫_{−1}^{1} p dμ = 1. Zero outside [−1, 1].
    virtual double pdf(double mu) const = 0;
    // ∫_{−1}^{μ} p dμ', clamped to [0, 1].
    virtual double cdf(double mu) const = 0;
    // The inverse of cdf: μ for ξ uniform in [0, 1); ξ = 0 gives −1, ξ → 1 gives +1.
    virtual double sampleMu(double xi) const = 0;
    // ⟨μ⟩ = ∫ μ p dμ (the anisotropy factor g).
    virtual double meanCosine() const = 0;
    // Identifies the function exactly, for cache keys: "hg:g=<%.17g>" or "tabulated:<hash>".
    virtual std::string cacheKey() const = 0;
    // For messages and file attributes, e.g. "Henyey-Greenstein g=0.6".
    virtual std::string describe() const = 0;
};

// Henyey & Greenstein (1941), paper 000 eq. 1: p(μ) = (1 − g²) / (2 (1 + g² − 2gμ)^{3/2}).
class HenyeyGreenstein final : public PhaseFunction {
public:
    // Below this |g| the closed forms cancel catastrophically; the first-order expansion in g is
    // used instead (shared/DESIGN.md asks for an isotropic branch; the first-order term makes it
    // continuous with the closed form to ~g², i.e. 1e-8, at the threshold).
    static constexpr double k_smallG = 1e-4;

    // Throws dustdome::Error unless g is finite and |g| < 1 (|g| = 1 is a delta function).
    explicit HenyeyGreenstein(double g);

    double g() const { return m_g; }

    double pdf(double mu) const override;
    double cdf(double mu) const override;
    double sampleMu(double xi) const override { return sample(xi); }
    double meanCosine() const override { return m_g; }
    std::string cacheKey() const override;
    std::string describe() const override;

    // Non-virtual, for the Monte-Carlo kernel. Paper 000 appendix:
    // μ = (1/2g) [1 + g² − ((1 − g²)/(1 − g + 2gξ))²].
    double sample(double xi) const {
        if (m_small) {
            // First order in g of the HG inverse CDF: F(μ) ≈ (μ+1)/2 + (3g/4)(μ² − 1) gives
            // μ ≈ s + (3g/2)(1 − s²) with s = 2ξ − 1 (isotropic at g = 0).
            const double s = 2.0 * xi - 1.0;
            return s + 1.5 * m_g * (1.0 - s * s);
        }
        const double t = m_oneMinusG2 / (m_oneMinusG + m_twoG * xi);
        double mu = (m_onePlusG2 - t * t) * m_inv2G;
        // Rounding can step just outside [−1, 1] for |g| near 1.
        return mu < -1.0 ? -1.0 : (mu > 1.0 ? 1.0 : mu);
    }

private:
    double m_g;
    bool m_small;
    double denominator(double mu) const;
    double m_oneMinusG2, m_oneMinusG, m_onePlusG2, m_twoG, m_inv2G;
};

// A measured phase function read from a file, linear between its samples.
//
// File format (docs/optics.md): UTF-8 text, one sample per line, two numbers separated by
// whitespace or a comma: μ and p(μ). '#' starts a comment; blank lines are ignored. μ must
// increase strictly from exactly −1 to exactly +1 (at least 2 samples); p must be finite and
// ≥ 0, not all zero. Any overall scale is allowed: the function is normalized on load so that
// ∫ p dμ = 1 (trapezoid rule, exact for the piecewise-linear p). Sampling inverts the piecewise-
// quadratic CDF exactly.
class TabulatedPhaseFunction final : public PhaseFunction {
public:
    // mu, p as described above; throws dustdome::Error on invalid samples (with the index).
    TabulatedPhaseFunction(std::vector<double> mu, std::vector<double> p, std::string source = {});

    // Reads the file; throws dustdome::InputError "file:line:col: error: ..." on a bad line and
    // dustdome::Error if the file cannot be read.
    static TabulatedPhaseFunction load(const std::filesystem::path& path);

    double pdf(double mu) const override;
    double cdf(double mu) const override;
    double sampleMu(double xi) const override { return sample(xi); }
    double meanCosine() const override { return m_meanCosine; }
    std::string cacheKey() const override;
    std::string describe() const override;

    double sample(double xi) const;

    const std::vector<double>& mu() const { return m_mu; }
    const std::vector<double>& values() const { return m_p; }  // normalized

private:
    std::vector<double> m_mu, m_p, m_cdf;
    double m_meanCosine = 0.0;
    std::string m_source;
    std::string m_hash;
};

// HG for the given g, or the tabulated file when path is non-empty.
std::shared_ptr<const PhaseFunction> makePhaseFunction(double g,
                                                       const std::filesystem::path& tableFile = {});

}  // namespace dustdome::optics
