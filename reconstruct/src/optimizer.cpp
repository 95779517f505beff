#include "dustdome/reconstruct/optimizer.h"

#include "dustdome/base/check.h"
#include "dustdome/base/error.h"
#include "dustdome/base/minimize.h"

#include <LBFGSB.h>
#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <numbers>
#include <stdexcept>
#include <chrono>

namespace dustdome::reconstruct {

namespace {

constexpr double k_degree = std::numbers::pi / 180.0;

// The working units: the map spans r ∈ [0, 1], z ∈ [-1, 1], the image's larger side 2.
constexpr double k_extent = 1.0;

// Reference sizes of the scalars, so that the optimizer's variables are all of order one: with
// dust of unit depth per unit length at ρ = 0.5, p ≈ 0.5 and Φ = 40 the scattered light per unit
// length is ≈ 0.5/(2π) · 40/(4π 0.25) ≈ 1, as bright as unit emission (forward_model.h).
constexpr double k_starReference = 40.0;

// The smallest per-pixel noise (units of the image's peak) the objective assumes: below it the
// model's own discretisation error dominates (the forward model agrees with the 3D renderer to
// 0.6% of the peak, and with itself at twice the resolution to about 1e-4), so noise-free images
// get χ² units in which a step of 0.1 is still far below anything the fit can tell apart.
constexpr double k_noiseFloor = 1e-4;

// The solver sees χ² times this, so that LBFGSpp's test |f_{k-past} - f_k| <= δ max(1, |f|) is
// absolute (in χ² units, δ / k_solverScale) wherever χ² < 1 / k_solverScale.
constexpr double k_solverScale = 1e-6;

// A first-image trial whose χ² exceeds the profile's best by more than this has failed: the
// scan stops after two running, and the visible profile skips them (below the truth the fit
// fails fast, Rybicki 1987; measured, the test set at 64 px: Δχ² > 3000 15° below it).
constexpr double k_failedChi2 = 1e4;

struct Level {
    ObservedImage first, visible;
    ImageGeometry geometry;
    int nr = 0, nz = 0;
    // τ*'s operator for this level's map: it does not depend on the angles, so every stage and
    // angle trial at this level shares it.
    std::shared_ptr<const StarDepthOperator> depth;
    // Each image's noise per pixel at this level (2x2 means halve it per level), floored at
    // k_noiseFloor: the χ² units of the objective.
    double noiseFirst = 0.0, noiseVisible = 0.0;
    // The infrared pipeline with a dust temperature: each cell's emission per unit dust,
    // B_λ(T(ρ)) / B_λ(T(1)) at its centre (empty: the infrared image traces the dust itself).
    std::vector<double> emissivity;
};

// The map the first image sees: the gas (radio), the dust (infrared), or the dust's thermal
// emission where a temperature is given.
Map firstImageMap(const Nebula& n, const Level& lv, bool firstTracesGas) {
    if (firstTracesGas) return n.gas;
    Map e = n.dust;
    if (!lv.emissivity.empty())
        for (std::size_t c = 0; c < e.size(); ++c) e.values[c] *= lv.emissivity[c];
    return e;
}

ObservedImage withWeights(ObservedImage img) {
    if (img.weights.empty()) img.weights.assign(img.values.size(), 1.0);
    return img;
}

// 2x2 weighted means: a coarse pixel averages the fine pixels it covers, by their weights.
ObservedImage downsample(const ObservedImage& in) {
    ObservedImage out;
    out.width = (in.width + 1) / 2;
    out.height = (in.height + 1) / 2;
    out.values.assign(std::size_t(out.width) * std::size_t(out.height), 0.0);
    out.weights.assign(out.values.size(), 0.0);
    for (int y = 0; y < in.height; ++y)
        for (int x = 0; x < in.width; ++x) {
            const std::size_t i = std::size_t(y) * std::size_t(in.width) + std::size_t(x);
            const std::size_t o = std::size_t(y / 2) * std::size_t(out.width) + std::size_t(x / 2);
            out.values[o] += in.weights[i] * in.values[i];
            out.weights[o] += in.weights[i];
        }
    for (std::size_t o = 0; o < out.values.size(); ++o) {
        if (out.weights[o] > 0.0) out.values[o] /= out.weights[o];
        out.weights[o] /= 4.0;  // the fraction of the coarse pixel that was observed
    }
    return out;
}

std::vector<Level> buildLevels(const ObservedImage& first, const ObservedImage& visible, double cx,
                               double cy, int levels, double inclination, double orientation,
                               int mapCellsPerPixel, const MarchOptions& march, double noiseFirst,
                               double noiseVisible, const std::optional<DustTemperature>& thermal) {
    std::vector<Level> out(static_cast<std::size_t>(levels));
    const int size = std::max(first.width, first.height);
    for (int l = 0; l < levels; ++l) {
        Level& lv = out[std::size_t(l)];
        lv.first = l == 0 ? withWeights(first) : downsample(out[std::size_t(l - 1)].first);
        lv.visible = l == 0 ? withWeights(visible) : downsample(out[std::size_t(l - 1)].visible);
        const double scale = std::pow(2.0, l);
        lv.geometry = {.width = lv.first.width,
                       .height = lv.first.height,
                       .pixelSize = 2.0 * k_extent / size * scale,
                       .centerX = cx / scale,
                       .centerY = cy / scale,
                       .inclinationDeg = inclination,
                       .orientationDeg = orientation};
        // The finest map: one cell per pixel along z (paper 001 section 3.1: the map's
        // resolution up to that of the images), half as many along r ∈ [0, 1].
        lv.nz = std::max(4, (size * mapCellsPerPixel) >> l);
        lv.nr = std::max(2, lv.nz / 2);
        lv.depth = std::make_shared<const StarDepthOperator>(lv.nr, lv.nz, k_extent, k_extent,
                                                             march.stepCells);
        lv.noiseFirst = std::max(noiseFirst, k_noiseFloor) / scale;
        lv.noiseVisible = std::max(noiseVisible, k_noiseFloor) / scale;
        if (thermal) {
            const Map shape(lv.nr, lv.nz, k_extent, k_extent);
            lv.emissivity.resize(shape.size());
            for (int iz = 0; iz < lv.nz; ++iz)
                for (int ir = 0; ir < lv.nr; ++ir)
                    lv.emissivity[std::size_t(ir) + std::size_t(lv.nr) * std::size_t(iz)] =
                        thermal->relativeEmission(std::hypot(
                            (ir + 0.5) * shape.cellR(), -k_extent + (iz + 0.5) * shape.cellZ()));
        }
    }
    return out;
}

// Which images a stage fits and which unknowns it frees.
struct Stage {
    std::string name;
    bool fitFirst = false, fitVisible = false;
    bool firstTracesGas = true;  // radio: U' is the gas' emission; infrared: I is the dust's
    bool freeGas = false, freeDust = false;
    bool freeEmissionScale = false, freeDustScale = false, freeStar = false;
};

struct StageResult {
    double objective = 0.0;                     // χ² (+ the TV term in χ² units)
    double firstLoss = 0.0, visibleLoss = 0.0;  // per pixel
    int iterations = 0;
    bool converged = false;  // stopped by the Δχ² test, not the iteration budget
};

class StageProblem {
public:
    StageProblem(Nebula& nebula, const Level& level, const Stage& stage,
                 const ReconstructionSettings& settings, int levelIndex, int levels,
                 int& evaluations)
        : m_neb(nebula),
          m_level(level),
          m_stage(stage),
          m_settings(settings),
          m_levelIndex(levelIndex),
          m_levels(levels),
          m_evaluations(evaluations),
          m_pixels(double(level.geometry.width) * double(level.geometry.height)),
          m_plan(nebula, level.geometry, settings.march),
          m_projection(m_plan),
          m_solve{.emissionScale = settings.solveLinearScalars && stage.freeEmissionScale,
                  .starLuminosity = settings.solveLinearScalars && stage.freeStar} {
        // Jacobi preconditioning of the first image's stage: each map variable in units of its
        // sensitivity √(Σ_pixels (∂P/∂m_c)²), the exact Gauss-Newton diagonal of the linear
        // emission-only projection (cells near the axis, with a small revolved volume, are seen
        // ~N times less than those far out: without it the solver's steps are set by the
        // stiffest cells and the rest converge slowly; measured 1.3-1.7x fewer evaluations).
        // Not for the visible stage, whose sensitivity is the star's 1/ρ² and the gas behind
        // the dust: the projection's diagonal slowed its dust fits (measured).
        m_scale = Eigen::VectorXd::Ones(size());
        if (!settings.precondition || m_stage.fitVisible) return;
        std::vector<double> h = m_projection.diagonal();
        if (m_stage.fitFirst && !m_stage.firstTracesGas && !m_level.emissivity.empty())
            for (std::size_t c = 0; c < h.size(); ++c)
                h[c] *= m_level.emissivity[c] * m_level.emissivity[c];
        Eigen::VectorXd hx(size());
        Eigen::Index k = 0;
        if (m_stage.freeGas) packGradient(m_neb.gas, h, hx, k);
        if (m_stage.freeDust) packGradient(m_neb.dust, h, hx, k);
        const double top = k > 0 ? hx.head(k).maxCoeff() : 0.0;
        if (!(top > 0.0)) return;
        for (Eigen::Index i = 0; i < k; ++i) m_scale[i] = std::max(std::sqrt(hx[i] / top), 1e-3);
    }

    // With equatorial symmetry (settings.equatorialSymmetry) a map's free variables are its
    // cells with z > 0 (iz >= nz/2), each mirrored onto iz' = nz - 1 - iz.
    bool symmetric(const Map& m) const { return m_settings.equatorialSymmetry && m.nz % 2 == 0; }
    Eigen::Index mapVariables(const Map& m) const {
        return Eigen::Index(symmetric(m) ? m.size() / 2 : m.size());
    }
    void packMap(const Map& m, Eigen::VectorXd& x, Eigen::Index& k) const {
        if (!symmetric(m)) {
            for (double v : m.values) x[k++] = v;
            return;
        }
        for (int iz = m.nz / 2; iz < m.nz; ++iz)
            for (int ir = 0; ir < m.nr; ++ir)
                x[k++] = 0.5 * (m.at(ir, iz) + m.at(ir, m.nz - 1 - iz));
    }
    void unpackMap(Map& m, const Eigen::VectorXd& x, Eigen::Index& k) const {
        if (!symmetric(m)) {
            for (double& v : m.values) v = x[k++];
            return;
        }
        for (int iz = m.nz / 2; iz < m.nz; ++iz)
            for (int ir = 0; ir < m.nr; ++ir) m.at(ir, iz) = m.at(ir, m.nz - 1 - iz) = x[k++];
    }
    // The chain rule through the mirror: a variable's gradient sums its two cells'.
    void packGradient(const Map& m, const std::vector<double>& g, Eigen::VectorXd& x,
                      Eigen::Index& k) const {
        if (!symmetric(m)) {
            for (double v : g) x[k++] = v;
            return;
        }
        for (int iz = m.nz / 2; iz < m.nz; ++iz)
            for (int ir = 0; ir < m.nr; ++ir)
                x[k++] = g[std::size_t(ir) + std::size_t(m.nr) * std::size_t(iz)] +
                         g[std::size_t(ir) + std::size_t(m.nr) * std::size_t(m.nz - 1 - iz)];
    }

    // k_e and Φ enter the visible image linearly: with settings.solveLinearScalars they are
    // solved exactly at every evaluation (variable projection, forward_model.h) instead of being
    // the solver's variables.
    bool emissionVariable() const {
        return m_stage.freeEmissionScale && !m_solve.emissionScale;
    }
    bool starVariable() const { return m_stage.freeStar && !m_solve.starLuminosity; }
    Eigen::VectorXd pack() const {
        Eigen::VectorXd x(size());
        Eigen::Index k = 0;
        if (m_stage.freeGas) packMap(m_neb.gas, x, k);
        if (m_stage.freeDust) packMap(m_neb.dust, x, k);
        if (emissionVariable()) x[k++] = m_neb.scalars.emissionScale;
        if (m_stage.freeDustScale) x[k++] = m_neb.scalars.dustScale;
        if (starVariable()) x[k++] = m_neb.scalars.starLuminosity / k_starReference;
        return x;
    }
    void unpack(const Eigen::VectorXd& x) {
        Eigen::Index k = 0;
        if (m_stage.freeGas) unpackMap(m_neb.gas, x, k);
        if (m_stage.freeDust) unpackMap(m_neb.dust, x, k);
        if (emissionVariable()) m_neb.scalars.emissionScale = x[k++];
        if (m_stage.freeDustScale) m_neb.scalars.dustScale = x[k++];
        if (starVariable()) m_neb.scalars.starLuminosity = x[k++] * k_starReference;
    }
    int scalarVariables() const {
        return int(emissionVariable()) + int(m_stage.freeDustScale) + int(starVariable());
    }
    Eigen::Index size() const {
        Eigen::Index n = 0;
        if (m_stage.freeGas) n += mapVariables(m_neb.gas);
        if (m_stage.freeDust) n += mapVariables(m_neb.dust);
        return n + scalarVariables();
    }
    Eigen::VectorXd lowerBounds() const {
        Eigen::VectorXd lb = Eigen::VectorXd::Zero(size());
        // The scale of a fixed map must stay positive, or its map would be switched off.
        Eigen::Index k = size() - scalarVariables();
        if (emissionVariable()) lb[k++] = 1e-6;
        if (m_stage.freeDustScale) lb[k++] = 1e-6;
        return lb;
    }

    // The objective, in χ²: Σ_images Σ w r² / σ² = 2 P loss / σ² per image (P pixels at this
    // level, loss per pixel, σ the level's noise) + the TV term on the free maps, whose weight is
    // per pixel of loss and so takes the χ² units of the image the stage fits.
    double operator()(const Eigen::VectorXd& y, Eigen::VectorXd& grad) {
        const Eigen::VectorXd x = y.cwiseQuotient(m_scale);
        unpack(x);
        const std::size_t cells = m_neb.gas.size();
        std::vector<double> gGas(cells, 0.0), gDust(cells, 0.0);
        double gE = 0.0, gD = 0.0, gS = 0.0;
        StageResult r;
        const double cFirst = 2.0 * m_pixels / (m_level.noiseFirst * m_level.noiseFirst);
        const double cVisible = 2.0 * m_pixels / (m_level.noiseVisible * m_level.noiseVisible);
        if (m_stage.fitFirst) {
            const LossAndGradient lg = m_projection.lossAndGradient(
                firstImageMap(m_neb, m_level, m_stage.firstTracesGas), 1.0, m_level.first.values,
                m_level.first.weights);
            r.firstLoss = lg.loss / m_pixels;
            auto& target = m_stage.firstTracesGas ? gGas : gDust;
            const bool thermal = !m_stage.firstTracesGas && !m_level.emissivity.empty();
            for (std::size_t i = 0; i < cells; ++i)
                target[i] += cFirst * lg.gradient.gas[i] / m_pixels *
                             (thermal ? m_level.emissivity[i] : 1.0);
        }
        if (m_stage.fitVisible) {
            const LossAndGradient lg =
                lossAndGradient(m_neb, m_plan, ModelTerms::Full, m_level.visible.values,
                                m_level.visible.weights, m_level.depth.get(), m_solve);
            m_neb.scalars = lg.scalars;
            r.visibleLoss = lg.loss / m_pixels;
            const double c = cVisible / m_pixels;
            for (std::size_t i = 0; i < cells; ++i) {
                gGas[i] += c * lg.gradient.gas[i];
                gDust[i] += c * lg.gradient.dust[i];
            }
            gE = c * lg.gradient.emissionScale;
            gD = c * lg.gradient.dustScale;
            gS = c * lg.gradient.starLuminosity;
        }
        double f = cFirst * r.firstLoss + cVisible * r.visibleLoss;
        m_lastChi2 = f;
        if (m_settings.tvWeight > 0.0) {
            const double cMain = m_stage.fitVisible ? cVisible : cFirst;
            const double w = cMain * m_settings.tvWeight;
            if (m_stage.freeGas) f += totalVariation(m_neb.gas, m_settings.tvEpsilon, &gGas, w);
            if (m_stage.freeDust) f += totalVariation(m_neb.dust, m_settings.tvEpsilon, &gDust, w);
        }
        // Priors on the dust fitted to the visible image (docs/reconstruct.md "Limits"), in the
        // visible image's χ² units like TV.
        if (m_stage.freeDust && m_stage.fitVisible) {
            if (m_settings.dustTvWeight > 0.0)
                f += totalVariation(m_neb.dust, m_settings.tvEpsilon, &gDust,
                                    cVisible * m_settings.dustTvWeight);
            if (m_settings.dustMassWeight > 0.0)
                f += dustMass(m_neb.dust, &gDust, cVisible * m_settings.dustMassWeight);
            if (m_settings.dustToGasWeight > 0.0)
                f += dustToGas(m_neb.dust, m_neb.gas, &gDust, cVisible * m_settings.dustToGasWeight);
        }
        grad.resize(size());
        Eigen::Index k = 0;
        if (m_stage.freeGas) packGradient(m_neb.gas, gGas, grad, k);
        if (m_stage.freeDust) packGradient(m_neb.dust, gDust, grad, k);
        if (emissionVariable()) grad[k++] = gE;
        if (m_stage.freeDustScale) grad[k++] = gD;
        if (starVariable()) grad[k++] = gS * k_starReference;
        ++m_evaluations;
        ++m_stageEvaluations;
        if (f < m_best.objective || m_bestX.size() == 0) {
            r.objective = f;
            m_best = r;
            m_bestX = x;
            m_bestScalars = m_neb.scalars;
        }
        grad = grad.cwiseQuotient(m_scale);
        if (m_settings.progress)
            m_settings.progress({m_stage.name, m_levelIndex, m_levels, m_level.geometry.width,
                                 m_level.geometry.height, m_stageEvaluations, f});
        grad *= k_solverScale;
        return f * k_solverScale;
    }

    // L-BFGS-B until three iterations gain less than settings.convergenceChi2 in χ² (or the
    // budget is spent).
    StageResult run(int maxIterations) {
        Eigen::VectorXd x = pack().cwiseProduct(m_scale);
        const Eigen::VectorXd lb = lowerBounds();
        const Eigen::VectorXd ub =
            Eigen::VectorXd::Constant(x.size(), std::numeric_limits<double>::infinity());
        LBFGSpp::LBFGSBParam<double> param;
        param.m = 10;
        param.max_iterations = maxIterations;
        param.epsilon = 0.0;  // the gradient tests are off: only Δχ² decides
        param.epsilon_rel = 0.0;
        param.past = 3;
        param.delta = m_settings.convergenceChi2 * k_solverScale;
        param.max_linesearch = 30;
        LBFGSpp::LBFGSBSolver<double> solver(param);
        double fx = 0.0;
        int iterations = maxIterations;
        bool converged = false;
        try {
            iterations = solver.minimize(*this, x, fx, lb, ub);
            converged = iterations < maxIterations;
        } catch (const std::exception&) {
            // The line search gave up: no direction lowers χ² any more (a flat or
            // rounding-limited objective). Keep the best point evaluated so far, which is what
            // the optimizer would have returned.
            converged = true;
        }
        if (m_bestX.size() > 0) {
            unpack(m_bestX);
            m_neb.scalars = m_bestScalars;
        }
        m_best.iterations = iterations;
        m_best.converged = converged;
        return m_best;
    }

    // The visible stage's dust map scaled as a whole, d → c d, with k_e and Φ solved at each c
    // (settings.solveLinearScalars): the valley along which the image hardly changes (thin dust
    // lit by a bright star against thicker dust and a dimmer star: the scattered light of thin
    // dust is ∝ Φ d, paper 001 eq. 2) and which a fit from zero maps can end in at its thin end
    // (docs/reconstruct.md "Priors on the dust": Φ 6339x the truth's). c is chosen by the
    // image's χ² alone on log10 c ∈ [−2, 2] every half decade, then a golden section (Kiefer
    // 1953) to 0.05 decades about the best: the dust-to-gas prior scales as c² and, in the
    // objective, pulls fits toward the thin end where the image no longer tells (measured,
    // 64 px, searched at every level by the objective: the ring and lobes at 90°, o 130°, Φ
    // 1.0e10 for the true maps' 3.0; by χ² at the finest level, 3.02). The map is moved to
    // that c only where the whole objective (priors included) drops; returns the drop.
    double searchDustScale() {
        if (!m_stage.freeDust || !m_stage.fitVisible || !m_solve.starLuminosity ||
            m_bestX.size() == 0)
            return 0.0;
        const StageResult saved = m_best;
        const Eigen::VectorXd savedX = m_bestX;
        const ModelScalars savedScalars = m_bestScalars;
        unpack(savedX);
        const Map start = m_neb.dust;
        double bestLog = 0.0, bestChi2 = std::numeric_limits<double>::infinity();
        const auto at = [&](double logScale) {
            const double c = std::pow(10.0, logScale);
            for (std::size_t i = 0; i < start.size(); ++i) m_neb.dust.values[i] = c * start.values[i];
            const Eigen::VectorXd y = pack().cwiseProduct(m_scale);
            Eigen::VectorXd g;
            (void)(*this)(y, g);
            return m_lastChi2;
        };
        const auto chi2At = [&](double logScale) {
            const double c2 = at(logScale);
            if (c2 < bestChi2) {
                bestChi2 = c2;
                bestLog = logScale;
            }
            return c2;
        };
        for (int k = -4; k <= 4; ++k) chi2At(0.5 * k);
        (void)goldenSectionMinimum(chi2At, bestLog - 0.5, bestLog + 0.5, 0.05);
        // Only the chosen c may replace the fit: the search's other points do not count.
        m_best = saved;
        m_bestX = savedX;
        m_bestScalars = savedScalars;
        if (bestLog != 0.0) (void)at(bestLog);
        unpack(m_bestX);
        m_neb.scalars = m_bestScalars;
        return saved.objective - m_best.objective;
    }

private:
    Nebula& m_neb;
    const Level& m_level;
    const Stage& m_stage;
    const ReconstructionSettings& m_settings;
    int m_levelIndex, m_levels;
    int& m_evaluations;
    int m_stageEvaluations = 0;
    double m_pixels;
    RayPlan m_plan;  // the level's geometry at these angles: fixed during the stage
    ProjectionMatrix m_projection;  // the emission-only image, from the plan
    LinearScalars m_solve;
    Eigen::VectorXd m_scale;  // the solver's variable per map variable (preconditioning)
    StageResult m_best{std::numeric_limits<double>::infinity(), 0.0, 0.0};
    Eigen::VectorXd m_bestX;
    ModelScalars m_bestScalars;
    double m_lastChi2 = 0.0;  // the last evaluation's χ² without the priors
};

std::vector<Stage> stagesOf(Pipeline p) {
    const bool radio = p == Pipeline::Radio || p == Pipeline::JointRadio;
    Stage first, second;
    first.fitFirst = true;
    first.firstTracesGas = radio;
    second.fitVisible = true;
    second.freeStar = true;
    if (radio) {
        // Paper 001 section 3.2.1: d_gas from U' (eq. 4), then d_dust from A (eq. 1) with d_gas
        // fixed up to the gas-to-dust intensity scale k_e.
        first.name = "gas from radio";
        first.freeGas = true;
        second.name = "dust from visible";
        second.freeDust = true;
        second.freeEmissionScale = true;
    } else {
        // Section 3.2.2: d_dust from I (eq. 5), then d_gas from A with d_dust fixed up to k_d.
        first.name = "dust from infrared";
        first.freeDust = true;
        second.name = "gas from visible";
        second.freeGas = true;
        second.freeDustScale = true;
    }
    return {first, second};
}

Stage jointStage(Pipeline p) {
    Stage s;
    s.name = "joint";
    s.fitFirst = s.fitVisible = true;
    s.firstTracesGas = p == Pipeline::Radio || p == Pipeline::JointRadio;
    s.freeGas = s.freeDust = s.freeStar = true;
    if (s.firstTracesGas)
        s.freeEmissionScale = true;
    else
        s.freeDustScale = true;
    return s;
}

Nebula initialNebula(const Level& lv, const ModelOptics& optics) {
    Nebula n;
    // Paper 001 section 3.1: "We always initialize the maps to be zero."
    n.gas = Map(lv.nr, lv.nz, k_extent, k_extent);
    n.dust = Map(lv.nr, lv.nz, k_extent, k_extent);
    n.optics = optics;
    n.scalars = {.emissionScale = 1.0, .dustScale = 1.0, .starLuminosity = 0.5 * k_starReference};
    return n;
}

void resampleTo(Nebula& n, const Level& lv) {
    n.gas = n.gas.resampled(lv.nr, lv.nz);
    n.dust = n.dust.resampled(lv.nr, lv.nz);
}

ImageFit fitOf(const Nebula& neb, const Level& lv, const RayPlan& plan, bool first,
               bool firstTracesGas) {
    ImageFit f;
    LossAndGradient lg;
    if (first) {
        lg = ProjectionMatrix(plan).lossAndGradient(firstImageMap(neb, lv, firstTracesGas), 1.0,
                                                    lv.first.values, lv.first.weights);
    } else {
        lg = lossAndGradient(neb, plan, ModelTerms::Full, lv.visible.values, lv.visible.weights,
                             lv.depth.get());
    }
    f.loss = lg.loss;
    f.rms = lg.weightSum > 0.0 ? std::sqrt(lg.sumSquared / lg.weightSum) : 0.0;
    f.rendered = std::move(lg.rendered);
    return f;
}

Map flippedZ(const Map& m) {
    Map out = m;
    for (int iz = 0; iz < m.nz; ++iz)
        for (int ir = 0; ir < m.nr; ++ir) out.at(ir, iz) = m.at(ir, m.nz - 1 - iz);
    return out;
}

double wrapDegrees(double o) {
    while (o > 180.0) o -= 360.0;
    while (o <= -180.0) o += 360.0;
    return o;
}

bool isRadio(Pipeline p) { return p == Pipeline::Radio || p == Pipeline::JointRadio; }

// The sequential pipeline of paper 001 section 3.2 (stage 1: the first image's map; stage 2: the
// visible image's free map and scalars with that map fixed) on a range of levels, for the angles
// the levels' geometries hold.
class SequentialFit {
public:
    SequentialFit(std::vector<Level>& levels, Pipeline pipeline, const ReconstructionSettings& s,
                  int& evaluations)
        : m_levels(levels), m_s(s), m_evaluations(evaluations), m_stages(stagesOf(pipeline)) {}

    struct Result {
        Nebula nebula;  // at the finest level run
        Map firstMap;   // stage 1's map there
        double firstLoss = 0.0, visibleLoss = 0.0;  // per pixel there (0: not fitted)
        bool converged = true;                      // every stage at every level
    };

    // Stage 1 on levels start..finest (start coarser or equal): from zero maps (paper 001
    // section 3.1) or from `warm` (a map of any size, resampled to `start`).
    Result first(int start, int finest, const Map* warm) {
        Result out;
        const bool radio = m_stages[0].firstTracesGas;
        Nebula neb = initialNebula(m_levels[std::size_t(start)], m_s.optics);
        if (warm) (radio ? neb.gas : neb.dust) = *warm;
        for (int l = start; l >= finest; --l) {
            const Level& lv = m_levels[std::size_t(l)];
            resampleTo(neb, lv);
            const StageResult r = runStage(neb, lv, m_stages[0], l, m_s.maxIterations);
            out.converged = out.converged && r.converged;
            out.firstLoss = r.firstLoss;
        }
        out.firstMap = radio ? neb.gas : neb.dust;
        out.nebula = std::move(neb);
        return out;
    }

    // Stage 2 on levels start..finest with stage 1's map `firstMap` (any size; resampled to
    // each level): from zero with the multi-start over the degenerate scalars at `start` and the
    // dust scale searched at `finest` (a warm start's scale is its fit's), or from `warm` (any
    // size).
    Result visible(int start, int finest, const Map& firstMap, const Nebula* warm) {
        Result out;
        const bool radio = m_stages[0].firstTracesGas;
        Nebula neb = warm ? *warm : initialNebula(m_levels[std::size_t(start)], m_s.optics);
        neb.optics = m_s.optics;
        out.firstMap = firstMap;
        for (int l = start; l >= finest; --l) {
            const Level& lv = m_levels[std::size_t(l)];
            resampleTo(neb, lv);
            (radio ? neb.gas : neb.dust) = firstMap.resampled(lv.nr, lv.nz);
            const StageResult r =
                l == start && !warm
                    ? multiStart(neb, lv, m_stages[1], l, l == finest)
                    : runStage(neb, lv, m_stages[1], l, m_s.maxIterations, l == finest && !warm);
            out.converged = out.converged && r.converged;
        }
        const Level& lv = m_levels[std::size_t(finest)];
        const double pixels = double(lv.geometry.width) * double(lv.geometry.height);
        const RayPlan plan(neb, lv.geometry, m_s.march);
        out.firstLoss = fitOf(neb, lv, plan, true, radio).loss / pixels;
        out.visibleLoss = fitOf(neb, lv, plan, false, radio).loss / pixels;
        out.firstMap = radio ? neb.gas : neb.dust;
        out.nebula = std::move(neb);
        return out;
    }

private:
    // One stage's fit; with `searchScale` (settings.dustScaleSearch, at the finest level of a
    // visible fit) the visible stage's dust scale is then searched
    // (StageProblem::searchDustScale) and, where that lowered χ², the fit continued: at the
    // level whose χ² counts, so the result is never worse than the fit alone (at the coarser
    // levels too it moved fits that then ended worse at the finest: measured, the hourglass at
    // 45°, the true end's fit at 72.6° χ² 9143 against 5561 at 64 px).
    StageResult runStage(Nebula& neb, const Level& lv, const Stage& stage, int l, int iterations,
                         bool searchScale = false) {
        StageProblem problem(neb, lv, stage, m_s, l, int(m_levels.size()), m_evaluations);
        StageResult r = problem.run(iterations);
        if (searchScale && m_s.dustScaleSearch &&
            problem.searchDustScale() > m_s.convergenceChi2)
            r = problem.run(iterations);
        return r;
    }

    // Stage 2 from several starts of the degenerate scalars, each fitted at this level and the
    // best kept. Radio: k_e and Φ enter linearly and are solved exactly at every evaluation
    // (settings.solveLinearScalars), so one start suffices; without that, Φ starts at 0.1, 1 and
    // 10 times its reference with k_e from the least-squares ratio of the visible image to the
    // gas' emission. Infrared: k_d (the dust's absorption, not linear) starts at 0.1, 1 and 10.
    StageResult multiStart(Nebula& neb, const Level& lv, const Stage& stage, int l,
                           bool searchScale) {
        const bool radio = stage.freeEmissionScale;
        const int n = radio && m_s.solveLinearScalars ? 1 : std::max(1, m_s.scalarStarts);
        if (radio) neb.scalars.emissionScale = emissionScaleEstimate(neb, lv);
        Nebula best = neb;
        StageResult bestResult;
        bestResult.objective = std::numeric_limits<double>::infinity();
        for (int k = 0; k < n; ++k) {
            // Decades centred on the reference: 1 start → the reference alone.
            const double factor = std::pow(10.0, k - 0.5 * (n - 1));
            Nebula trial = neb;
            if (radio) {
                trial.scalars.starLuminosity = 0.5 * k_starReference * factor;
            } else {
                trial.scalars.dustScale = factor;
                trial.scalars.starLuminosity = 0.5 * k_starReference;
            }
            const StageResult r = runStage(trial, lv, stage, l, m_s.maxIterations, searchScale);
            if (r.objective < bestResult.objective) {
                bestResult = r;
                best = std::move(trial);
            }
        }
        neb = std::move(best);
        return bestResult;
    }

    // k_e = Σ w A G / Σ w G² with G the gas' emission-only image: the visible image as if no
    // dust were there (paper 001 eq. 3's U' scaled to A).
    double emissionScaleEstimate(const Nebula& neb, const Level& lv) const {
        const std::vector<double> g =
            ProjectionMatrix(RayPlan(neb, lv.geometry, m_s.march)).apply(neb.gas.values);
        double ag = 0.0, gg = 0.0;
        for (std::size_t i = 0; i < g.size(); ++i) {
            ag += lv.visible.weights[i] * lv.visible.values[i] * g[i];
            gg += lv.visible.weights[i] * g[i] * g[i];
        }
        return gg > 0.0 && ag > 0.0 ? ag / gg : 1.0;
    }

    std::vector<Level>& m_levels;
    const ReconstructionSettings& m_s;
    int& m_evaluations;
    std::vector<Stage> m_stages;
};

// One angle trial at given angles on the trial levels.
struct Trial {
    double inclination = 0.0, orientation = 0.0;
    int level = 0;
    SequentialFit::Result fit;
    double chi2 = 0.0;  // of the images fitted, at `level`, in the level's noise units
};

void validateImages(const ObservedImage& first, const ObservedImage& visible) {
    for (const ObservedImage* img : {&first, &visible}) {
        if (img->width <= 0 || img->height <= 0 ||
            img->values.size() != std::size_t(img->width) * std::size_t(img->height))
            throw Error("reconstruct: an image has no pixels or the wrong number of values");
        if (!img->weights.empty() && img->weights.size() != img->values.size())
            throw Error("reconstruct: a mask has " + std::to_string(img->weights.size()) +
                        " values for an image of " + std::to_string(img->values.size()));
    }
    if (first.width != visible.width || first.height != visible.height)
        throw Error("reconstruct: the two images must be on one grid (" +
                    std::to_string(first.width) + "x" + std::to_string(first.height) + " and " +
                    std::to_string(visible.width) + "x" + std::to_string(visible.height) + ")");
}

// The inclination interval from the profile (docs/reconstruct.md "Angles"): χ² with each
// image's variance the level's noise², floored by the smallest residual variance any profile
// trial reaches (noise-free data count the model's own error as their noise); the angles within
// Δχ² ≤ threshold + 2√2 s of the best, s the trials' own scatter of χ², each end interpolated
// between the outermost trial inside and its neighbour outside. Fills the Δχ² of the
// profile and of the orientation trials, and the noises used. useFirst: χ² of both images (the
// first image's profile, whose trials fit it alone); else of the visible image alone (the
// visible profile, whose first image's χ² follows its map's discretisation).
void intervalFromProfile(Reconstruction& out, const Level& lv, int level,
                         const ReconstructionSettings& s, bool useFirst) {
    const double pixels = double(lv.geometry.width) * double(lv.geometry.height);
    double wFirst = 0.0, wVisible = 0.0;
    for (double w : lv.first.weights) wFirst += w;
    for (double w : lv.visible.weights) wVisible += w;
    double minFirst = std::numeric_limits<double>::infinity(), minVisible = minFirst;
    for (const AngleTrial& t : out.inclinationProfile) {
        minFirst = std::min(minFirst, 2.0 * t.firstLoss * pixels / wFirst);
        minVisible = std::min(minVisible, 2.0 * t.visibleLoss * pixels / wVisible);
    }
    const double down = std::pow(0.25, level);  // σ² at this level, 2x2 means per level
    const double varFirst =
        std::max({out.backgroundNoiseFirst * out.backgroundNoiseFirst * down, minFirst, 1e-30});
    const double varVisible = std::max(
        {out.backgroundNoiseVisible * out.backgroundNoiseVisible * down, minVisible, 1e-30});
    if (useFirst) out.noiseFirst = std::sqrt(varFirst / down);
    out.noiseVisible = std::sqrt(varVisible / down);
    const auto chi2 = [&](const AngleTrial& t) {
        return 2.0 * pixels *
               ((useFirst ? t.firstLoss / varFirst : 0.0) + t.visibleLoss / varVisible);
    };
    double bestChi2 = std::numeric_limits<double>::infinity();
    double inclination = 0.0;
    for (AngleTrial& t : out.inclinationProfile) {
        t.deltaChi2 = chi2(t);
        if (t.deltaChi2 < bestChi2) {
            bestChi2 = t.deltaChi2;
            inclination = t.inclinationDeg;
        }
    }
    // The trials' own scatter: each fit stops within its Δχ² tolerance of a (local) minimum, seen
    // as the differences of χ² between trials less than 2° apart, where the true profile changes
    // by far less. With s their RMS over √2 (one trial's scatter), a difference of two trials is
    // uncertain by √2 s; the threshold adds twice that to the noise's Δχ².
    double scatter2 = 0.0;
    int pairs = 0;
    for (std::size_t k = 1; k < out.inclinationProfile.size(); ++k) {
        const AngleTrial &a = out.inclinationProfile[k - 1], &b = out.inclinationProfile[k];
        if (b.inclinationDeg - a.inclinationDeg < 2.0) {
            scatter2 += (b.deltaChi2 - a.deltaChi2) * (b.deltaChi2 - a.deltaChi2);
            ++pairs;
        }
    }
    out.chi2Scatter = pairs > 0 ? std::sqrt(scatter2 / pairs / 2.0) : 0.0;
    out.chi2Threshold = s.chi2Threshold + 2.0 * std::sqrt(2.0) * out.chi2Scatter;
    out.inclinationLowDeg = out.inclinationHighDeg = inclination;
    std::size_t lowest = out.inclinationProfile.size(), highest = 0;
    for (std::size_t k = 0; k < out.inclinationProfile.size(); ++k) {
        AngleTrial& t = out.inclinationProfile[k];
        t.deltaChi2 -= bestChi2;
        if (t.deltaChi2 <= out.chi2Threshold) {
            lowest = std::min(lowest, k);
            highest = std::max(highest, k);
        }
    }
    // Each end of the interval where Δχ² crosses the threshold between the outermost trial
    // inside and its neighbour outside (the profile is sorted by angle), not at that trial: the
    // trials are 0.3-5° apart, and a narrow profile's interval would otherwise shrink to the
    // trials it happens to hold (measured at 128 px: the hourglass and the barrel at 73° ended
    // at 73.26° between trials at 72.36° and 73.26°). Interpolated in √Δχ², which is linear in
    // the angle on either side of a quadratic minimum.
    const auto crossing = [&](std::size_t in, std::size_t outside) {
        const AngleTrial &a = out.inclinationProfile[in], &b = out.inclinationProfile[outside];
        const double ra = std::sqrt(std::max(0.0, a.deltaChi2)), rb = std::sqrt(b.deltaChi2);
        const double rt = std::sqrt(out.chi2Threshold);
        const double f = rb > ra ? (rt - ra) / (rb - ra) : 0.0;
        return a.inclinationDeg + std::clamp(f, 0.0, 1.0) * (b.inclinationDeg - a.inclinationDeg);
    };
    if (lowest < out.inclinationProfile.size()) {
        out.inclinationLowDeg = lowest > 0 ? crossing(lowest, lowest - 1)
                                           : out.inclinationProfile[lowest].inclinationDeg;
        out.inclinationHighDeg = highest + 1 < out.inclinationProfile.size()
                                     ? crossing(highest, highest + 1)
                                     : out.inclinationProfile[highest].inclinationDeg;
    }
    // The orientation trials' Δχ² at their own level, relative to their best.
    double bestOrientation = std::numeric_limits<double>::infinity();
    for (const AngleTrial& t : out.orientationProfile)
        bestOrientation = std::min(bestOrientation, t.chi2);
    for (AngleTrial& t : out.orientationProfile) t.deltaChi2 = t.chi2 - bestOrientation;
}

}  // namespace

namespace {
// The visible image's χ² at level lv from its fit's loss (the mean squared residual's half, as
// chi2Of weighs each image): 2 N loss / σ² over the level's N pixels.
double visibleChi2(const Level& lv, double visibleLoss) {
    const double pixels = double(lv.geometry.width) * double(lv.geometry.height);
    return 2.0 * pixels * visibleLoss / (lv.noiseVisible * lv.noiseVisible);
}

// The volume of cell (ir, iz) of the revolved map over the map's volume: 2π r dr dz / (π R² 2H).
double volumeFraction(const Map& m, int ir) {
    return 2.0 * (ir + 0.5) * m.cellR() * m.cellR() * m.cellZ() /
           (m.radius * m.radius * 2.0 * m.halfHeight);
}
}  // namespace

double dustMass(const Map& dust, std::vector<double>* grad, double weight) {
    double mass = 0.0;
    for (int iz = 0; iz < dust.nz; ++iz)
        for (int ir = 0; ir < dust.nr; ++ir) {
            const double v = volumeFraction(dust, ir);
            mass += v * dust.at(ir, iz);
            if (grad) (*grad)[std::size_t(ir) + std::size_t(dust.nr) * std::size_t(iz)] += weight * v;
        }
    return weight * mass;
}

double dustToGas(const Map& dust, const Map& gas, std::vector<double>* grad, double weight,
                 double* ratio) {
    DD_CHECK(dust.size() == gas.size());
    // q = ∫ d g dV / ∫ g² dV, the ratio that fits best (solved, as the linear scalars are).
    double dg = 0.0, gg = 0.0;
    for (int iz = 0; iz < dust.nz; ++iz)
        for (int ir = 0; ir < dust.nr; ++ir) {
            const double v = volumeFraction(dust, ir), g = gas.at(ir, iz);
            dg += v * dust.at(ir, iz) * g;
            gg += v * g * g;
        }
    const double q = gg > 0.0 ? std::max(0.0, dg / gg) : 0.0;
    if (ratio) *ratio = q;
    double misfit = 0.0;
    for (int iz = 0; iz < dust.nz; ++iz)
        for (int ir = 0; ir < dust.nr; ++ir) {
            const double v = volumeFraction(dust, ir);
            const double r = dust.at(ir, iz) - q * gas.at(ir, iz);
            misfit += v * r * r;
            // At the optimal q the derivative through q vanishes (envelope theorem).
            if (grad)
                (*grad)[std::size_t(ir) + std::size_t(dust.nr) * std::size_t(iz)] +=
                    weight * 2.0 * v * r;
        }
    return weight * misfit;
}

double totalVariation(const Map& m, double eps, std::vector<double>* grad, double weight) {
    const double dr = m.cellR(), dz = m.cellZ();
    const double area = dr * dz / (m.radius * 2.0 * m.halfHeight);
    double tv = 0.0;
    for (int iz = 0; iz < m.nz; ++iz)
        for (int ir = 0; ir < m.nr; ++ir) {
            const double v = m.at(ir, iz);
            const double gr = ir + 1 < m.nr ? (m.at(ir + 1, iz) - v) / dr : 0.0;
            const double gz = iz + 1 < m.nz ? (m.at(ir, iz + 1) - v) / dz : 0.0;
            const double t = std::sqrt(gr * gr + gz * gz + eps * eps);
            tv += t * area;
            if (!grad) continue;
            const double c = weight * area / t;
            auto& g = *grad;
            const std::size_t i = std::size_t(ir) + std::size_t(m.nr) * std::size_t(iz);
            if (ir + 1 < m.nr) {
                g[i + 1] += c * gr / dr;
                g[i] -= c * gr / dr;
            }
            if (iz + 1 < m.nz) {
                g[i + std::size_t(m.nr)] += c * gz / dz;
                g[i] -= c * gz / dz;
            }
        }
    return weight * tv;
}

const char* pipelineName(Pipeline p) {
    switch (p) {
        case Pipeline::Radio:
            return "radio";
        case Pipeline::Infrared:
            return "infrared";
        case Pipeline::JointRadio:
            return "joint (radio)";
        case Pipeline::JointInfrared:
            return "joint (infrared)";
    }
    return "?";
}

double DustTemperature::relativeEmission(double rho) const {
    // Planck: B_λ(T) ∝ 1 / (exp(hc/λkT) - 1) at fixed λ, hc/k = 14387.77 µm K.
    const double t = temperatureK * std::pow(std::max(rho, 1e-3), exponent);
    return std::expm1(14387.77 / (wavelengthMicron * temperatureK)) /
           std::expm1(14387.77 / (wavelengthMicron * t));
}

double radioToHalpha(double jansky, double frequencyGHz) {
    return 6.85e-10 * frequencyGHz * jansky;  // paper 001 eq. 3 ([LK05])
}

BackgroundEstimate estimateBackground(const ObservedImage& img,
                                      const std::vector<double>* backgroundMask) {
    if (backgroundMask && backgroundMask->size() != img.values.size())
        throw Error("reconstruct: the background mask has " +
                    std::to_string(backgroundMask->size()) + " values for an image of " +
                    std::to_string(img.values.size()));
    std::vector<double> v;
    const double cx = 0.5 * img.width, cy = 0.5 * img.height;
    const double r2 =
        0.25 * double(std::min(img.width, img.height)) * std::min(img.width, img.height);
    for (int y = 0; y < img.height; ++y)
        for (int x = 0; x < img.width; ++x) {
            const std::size_t i = std::size_t(y) * std::size_t(img.width) + std::size_t(x);
            if (!img.weights.empty() && !(img.weights[i] > 0.0)) continue;
            const double dx = x + 0.5 - cx, dy = y + 0.5 - cy;
            const bool outside =
                backgroundMask ? (*backgroundMask)[i] > 0.0 : dx * dx + dy * dy > r2;
            if (outside) v.push_back(img.values[i]);
        }
    BackgroundEstimate b;
    const auto median = [](std::vector<double> a) {
        const auto mid = a.begin() + std::ptrdiff_t(a.size() / 2);
        std::nth_element(a.begin(), mid, a.end());
        double m = *mid;
        if (a.size() % 2 == 0) m = 0.5 * (m + *std::max_element(a.begin(), mid));
        return m;
    };
    // Sigma clipping (e.g. astropy's sigma_clipped_stats): the median and 1.4826 MAD (the
    // Gaussian σ of the median absolute deviation) of the values within 3σ, until none changes.
    for (int iteration = 0; iteration < 20 && !v.empty(); ++iteration) {
        b.level = median(v);
        std::vector<double> dev(v.size());
        for (std::size_t k = 0; k < v.size(); ++k) dev[k] = std::abs(v[k] - b.level);
        b.sigma = 1.4826 * median(dev);
        std::vector<double> kept;
        for (double x : v)
            if (std::abs(x - b.level) <= 3.0 * b.sigma) kept.push_back(x);
        if (kept.size() == v.size() || kept.empty()) break;
        v = std::move(kept);
    }
    b.pixels = int(v.size());
    return b;
}

void estimateCenter(const ObservedImage& img, const BackgroundEstimate& bg, double& cx,
                    double& cy) {
    double sx = 0.0, sy = 0.0, sw = 0.0;
    for (int y = 0; y < img.height; ++y)
        for (int x = 0; x < img.width; ++x) {
            const std::size_t i = std::size_t(y) * std::size_t(img.width) + std::size_t(x);
            const double w = img.weights.empty() ? 1.0 : img.weights[i];
            const double v = img.values[i] - bg.level;
            if (!(w > 0.0) || v <= 3.0 * bg.sigma) continue;
            sx += w * v * (x + 0.5);
            sy += w * v * (y + 0.5);
            sw += w * v;
        }
    if (!(sw > 0.0)) throw Error("reconstruct: no pixel above the background to find the centre");
    cx = sx / sw;
    cy = sy / sw;
}

double principalAxisOrientation(const ObservedImage& img, double cx, double cy) {
    double sxx = 0.0, syy = 0.0, sxy = 0.0, sw = 0.0;
    for (int y = 0; y < img.height; ++y)
        for (int x = 0; x < img.width; ++x) {
            const std::size_t i = std::size_t(y) * std::size_t(img.width) + std::size_t(x);
            const double w =
                std::max(0.0, img.values[i]) * (img.weights.empty() ? 1.0 : img.weights[i]);
            const double X = x + 0.5 - cx, Y = -(y + 0.5 - cy);  // right, up
            sxx += w * X * X;
            syy += w * Y * Y;
            sxy += w * X * Y;
            sw += w;
        }
    if (!(sw > 0.0)) return 0.0;
    // The principal eigenvector of the covariance (paper 001 section 3.1) at angle θ from the
    // image's right; the axis (−sin o, cos o) (axisymmetric.h) along it gives o = θ − 90°.
    const double theta = 0.5 * std::atan2(2.0 * sxy, sxx - syy) / k_degree;
    double o = theta - 90.0;
    while (o <= -90.0) o += 180.0;
    while (o > 90.0) o -= 180.0;
    return o;
}

Reconstruction reconstruct(const ObservedImage& firstIn, const ObservedImage& visibleIn, double cx,
                           double cy, Pipeline pipeline, const ReconstructionSettings& s) {
    validateImages(firstIn, visibleIn);
    if (s.levels < 1) throw Error("reconstruct: --levels must be at least 1");
    const int size = std::max(firstIn.width, firstIn.height);
    int levelCount = s.levels;
    while (levelCount > 1 && (size >> (levelCount - 1)) < 4) --levelCount;

    Reconstruction out;
    out.pipeline = pipeline;
    out.initialOrientationDeg = principalAxisOrientation(withWeights(visibleIn), cx, cy);
    out.backgroundNoiseFirst = s.backgroundNoiseFirst ? *s.backgroundNoiseFirst : estimateBackground(firstIn).sigma;
    out.backgroundNoiseVisible = s.backgroundNoiseVisible ? *s.backgroundNoiseVisible : estimateBackground(visibleIn).sigma;
    double inclination = s.inclinationDeg.value_or(90.0);
    double orientation = s.orientationDeg.value_or(out.initialOrientationDeg);
    std::vector<Level> levels =
        buildLevels(firstIn, visibleIn, cx, cy, levelCount, inclination, orientation,
                    s.mapCellsPerPixel, s.march, out.backgroundNoiseFirst, out.backgroundNoiseVisible,
                    isRadio(pipeline) ? std::nullopt : s.dustTemperature);
    // The finest level whose image is at most `pixels` across (0: the finest of all).
    const auto levelFor = [&](int pixels) {
        if (pixels <= 0) return 0;
        int l = levelCount - 1;
        while (l > 0 && std::max(levels[std::size_t(l - 1)].geometry.width,
                                 levels[std::size_t(l - 1)].geometry.height) <= pixels)
            --l;
        return l;
    };
    const int coarsest = levelCount - 1;
    const int scanLevel = levelFor(s.searchImageSize);
    const int profileLevel = std::min(scanLevel, levelFor(s.profileImageSize));
    const int endLevel = std::max(profileLevel, levelFor(s.endImageSize));
    const int axisLevel = std::min(scanLevel, levelFor(s.axisImageSize));
    const auto setAngles = [&](double inc, double ori) {
        for (Level& lv : levels) {
            lv.geometry.inclinationDeg = inc;
            lv.geometry.orientationDeg = ori;
        }
    };
    const auto chi2Of = [&](const SequentialFit::Result& f, int l) {
        const Level& lv = levels[std::size_t(l)];
        const double pixels = double(lv.geometry.width) * double(lv.geometry.height);
        return 2.0 * pixels *
               (f.firstLoss / (lv.noiseFirst * lv.noiseFirst) +
                f.visibleLoss / (lv.noiseVisible * lv.noiseVisible));
    };
    // Trials fit the first image without priors: its profile likelihood is that of a
    // non-negative least-squares problem, convex, so every trial's value is its minimum.
    ReconstructionSettings trialSettings = s;
    trialSettings.progress = nullptr;
    trialSettings.maxIterations = s.searchIterations;
    trialSettings.tvWeight = 0.0;
    SequentialFit trialFit(levels, pipeline, trialSettings, out.evaluations);
    // The first image alone at (inc, ori) on levels start..level, from zero or from `warm`.
    const auto firstTrial = [&](double inc, double ori, int start, int level, const Map* warm) {
        setAngles(inc, ori);
        Trial t;
        t.inclination = inc;
        t.orientation = wrapDegrees(ori);
        t.level = level;
        t.fit = trialFit.first(start, level, warm);
        t.chi2 = chi2Of(t.fit, level);
        if (s.progress)
            s.progress({"angles i=" + std::to_string(inc).substr(0, 5) +
                            " o=" + std::to_string(t.orientation).substr(0, 6),
                        level, levelCount, levels[std::size_t(level)].geometry.width,
                        levels[std::size_t(level)].geometry.height, 0, t.chi2});
        return t;
    };
    const auto angleTrialOf = [](const Trial& t) {
        AngleTrial a;
        a.inclinationDeg = t.inclination;
        a.orientationDeg = t.orientation;
        a.firstLoss = t.fit.firstLoss;
        a.visibleLoss = t.fit.visibleLoss;
        a.loss = a.firstLoss + a.visibleLoss;
        a.chi2 = t.chi2;
        a.converged = t.fit.converged;
        return a;
    };
    const auto golden = [&](double lo, double hi, const std::function<double(double)>& f) {
        (void)goldenSectionMinimum(f, lo, hi, s.angleTolerance);  // f records each trial
    };
    const auto best = [](const std::vector<Trial>& ts) {
        return *std::min_element(ts.begin(), ts.end(),
                                 [](const Trial& a, const Trial& b) { return a.chi2 < b.chi2; });
    };

    // Both ends of the axis for a first-image trial `t` (its angles, its map at t.level): the
    // visible stage fitted at `level` from zero, with a prior on its free map (without one the
    // free map fits the noise at either end alike: measured, the wrong end preferred by Δχ² 505
    // at the hourglass at 45°, 64 px); chi2 is the visible image's alone. The other end (orientation + 180°) has the same first map flipped in z
    // (axisymmetric.h: o + 180° with m(r, z) is 180° − i with m(r, −z), which projects alike).
    ReconstructionSettings endSettings = trialSettings;
    // The radio pipeline's dust carries the dust-to-gas prior (settings.dustToGasWeight); the
    // infrared pipeline's free map is the gas, smoothed by TV instead.
    endSettings.tvWeight = isRadio(pipeline) ? 0.0 : s.endTvWeight;
    endSettings.maxIterations = s.endIterations;
    SequentialFit endFit(levels, pipeline, endSettings, out.evaluations);
    const auto endTrials = [&](const Trial& t, int level) {
        std::vector<Trial> ends;
        for (int e = 0; e < 2; ++e) {
            const double o = t.orientation + 180.0 * e;
            setAngles(t.inclination, o);
            Trial u;
            u.inclination = t.inclination;
            u.orientation = wrapDegrees(o);
            u.level = level;
            u.fit = endFit.visible(coarsest, level, e == 0 ? t.fit.firstMap : flippedZ(t.fit.firstMap),
                                   nullptr);
            const Level& lv = levels[std::size_t(level)];
            u.chi2 = visibleChi2(lv, u.fit.visibleLoss);
            if (s.progress)
                s.progress({"axis end o=" + std::to_string(u.orientation).substr(0, 6), level,
                            levelCount, lv.geometry.width, lv.geometry.height, 0, u.chi2});
            ends.push_back(std::move(u));
        }
        return ends;
    };

    const auto t0 = std::chrono::steady_clock::now();
    // Where the evaluations and the time went, phase by phase (the report, the bench).
    auto phase = [&, evaluations = 0, seconds = 0.0](const char* what) mutable {
        const double now =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        out.phases.push_back({what, out.evaluations - evaluations, now - seconds});
        evaluations = out.evaluations;
        seconds = now;
    };
    std::optional<Map> firstMap;  // stage 1's map at the chosen angles, from the profile
    int firstMapLevel = coarsest;
    std::optional<Nebula> visibleStart;  // the chosen end's visible fit, at endLevel
    std::optional<Trial> endTrial;       // that fit, as a trial
    bool flipFirst = false;              // the chosen end is o + 180°: first maps flipped in z
    const bool search = s.refineAngles && !(s.inclinationDeg && s.orientationDeg);
    // The orientation the first image's profile trials are made at (before the end is chosen).
    double profileOrientation = orientation;
    // The profile likelihood in the inclination at the profile level (the full resolution
    // by default: coarser levels average the data 2x2 while the model samples pixel
    // centres, and their maps cannot hold thin shells), the first image's map fitted to
    // convergence at every trial. Its fit is a non-negative linear least-squares problem,
    // convex, so a warm start changes the cost of a trial, not its result: each trial
    // starts from the converged trial nearest in inclination.
    std::vector<Trial> profile;
    const auto profileTrial = [&](double inc) {
        const Map* warm = nullptr;
        double nearest = std::numeric_limits<double>::infinity();
        for (const Trial& t : profile)
            if (std::abs(t.inclination - inc) < nearest) {
                nearest = std::abs(t.inclination - inc);
                warm = &t.fit.firstMap;
            }
        profile.push_back(
            warm ? firstTrial(inc, profileOrientation, profileLevel, profileLevel, warm)
                 : firstTrial(inc, profileOrientation, coarsest, profileLevel, nullptr));
        return profile.back().chi2;
    };
    if (search) {
        // The inclination and the orientation's axis (mod 180°) from the first image alone: its
        // model is linear in its map (eq. 4 / 5) and its fits converge; the visible image's free
        // map can absorb any inclination's misfit (docs/reconstruct.md "Angles").
        if (!s.orientationDeg) {
            // The orientation at the search level. Every model's image is mirror-symmetric about
            // its projected axis, as the data's is about the nebula's, so the best orientation
            // hardly depends on the inclination tried; which of the covariance's principal axes
            // is the projected symmetry axis (a bipolar nebula's long axis, a ring's short one)
            // does. The first image cannot always tell: a torus edge-on and a rod along the
            // axis project alike (measured: the infrared image of an equatorial dust torus fits
            // the rod better). So each axis gets a coarse inclination scan of the first image and
            // a golden section of the orientation within ±15° at its best inclination (all at
            // the search level); then, at the axis level (settings.axisImageSize, the search
            // level by default), the first image's fit and the visible image's (both ends, the
            // end prior below) decide between the two by summed χ². The axes differ by far more
            // than the ends (Δχ² in the thousands on the test set), and at the end level these
            // four visible fits took half the reconstruction's time (measured, 64 px: the
            // orientation phase 4.4 s → 1.1 s, the same axis chosen in all 18 cases).
            const double o90 = orientation > 0.0 ? orientation - 90.0 : orientation + 90.0;
            std::vector<Trial> ori;
            double bestFamily = std::numeric_limits<double>::infinity();
            for (double o0 : {orientation, o90}) {
                std::vector<Trial> axis;
                for (double inc = 90.0; inc >= s.inclinationMin - 1e-9; inc -= 2.0 * s.inclinationScanStep)
                    axis.push_back(firstTrial(inc, o0, coarsest, scanLevel, nullptr));
                const double inc = best(axis).inclination;
                golden(o0 - 15.0, o0 + 15.0, [&](double o) {
                    axis.push_back(firstTrial(inc, o, coarsest, scanLevel, nullptr));
                    return axis.back().chi2;
                });
                ori.insert(ori.end(), axis.begin(), axis.end());
                const Trial b = best(axis);
                const Trial f = axisLevel == scanLevel ? b
                                : firstTrial(b.inclination, b.orientation, coarsest, axisLevel, nullptr);
                double visibleChi2 = std::numeric_limits<double>::infinity();
                for (const Trial& e : endTrials(f, axisLevel)) visibleChi2 = std::min(visibleChi2, e.chi2);
                out.axisCandidates.push_back({b.orientation, b.inclination, f.chi2, visibleChi2});
                if (f.chi2 + visibleChi2 < bestFamily) {
                    bestFamily = f.chi2 + visibleChi2;
                    orientation = b.orientation;
                }
            }
            for (const Trial& t : ori) out.orientationProfile.push_back(angleTrialOf(t));
            phase("orientation");
        }
        profileOrientation = orientation;
        if (s.inclinationDeg) {
            profileTrial(inclination);
        } else {
            // The scan, down from 90°. The profile can have more than one minimum, and narrow
            // ones: a thin shell's has a dip about 3° wide at the truth and a second minimum at
            // 90°, where any image symmetric about its axis can be fitted (measured: hourglass
            // at 73°). Below the truth the fit fails fast (Rybicki 1987): the scan stops once
            // χ² has risen by more than 1e4 over its best twice running.
            double bestChi2 = std::numeric_limits<double>::infinity();
            int rising = 0;
            for (double inc = 90.0; inc >= s.inclinationMin - 1e-9; inc -= s.inclinationScanStep) {
                const double c = profileTrial(inc);
                bestChi2 = std::min(bestChi2, c);
                rising = c > bestChi2 + k_failedChi2 ? rising + 1 : 0;
                if (rising >= 2) break;
            }
            // The two lowest local minima of the scan, each refined by a golden section within
            // a scan step; the lower wins (settings.inclinationFromVisible off: the estimate is
            // the first image's; on, the visible profile below refines it instead).
            std::vector<Trial> scan = profile;
            std::sort(scan.begin(), scan.end(), [](const Trial& x, const Trial& y) {
                return x.inclination < y.inclination;
            });
            std::vector<const Trial*> minima;
            for (std::size_t k = 0; k < scan.size(); ++k)
                if ((k == 0 || scan[k].chi2 <= scan[k - 1].chi2) &&
                    (k + 1 == scan.size() || scan[k].chi2 <= scan[k + 1].chi2))
                    minima.push_back(&scan[k]);
            std::sort(minima.begin(), minima.end(),
                      [](const Trial* x, const Trial* y) { return x->chi2 < y->chi2; });
            const std::size_t refined = s.inclinationFromVisible ? 0 : 2;
            for (std::size_t m = 0; m < std::min(refined, minima.size()); ++m) {
                const double c = minima[m]->inclination;
                golden(std::max(s.inclinationMin, c - s.inclinationScanStep),
                       std::min(90.0, c + s.inclinationScanStep), profileTrial);
            }
        }
        phase("inclination profile");
        Trial pb = best(profile);
        if (s.inclinationFromVisible && !s.inclinationDeg && pb.inclination >= 90.0 - 1e-9) {
            // The ends are chosen below 90°, where they differ (at 90° they are one nebula,
            // mirrored): at the best scan trial below it.
            std::vector<Trial> below;
            for (const Trial& t : profile)
                if (t.inclination < 90.0 - 1e-9) below.push_back(t);
            if (!below.empty()) pb = best(below);
        }
        inclination = pb.inclination;
        firstMap = pb.fit.firstMap;
        firstMapLevel = profileLevel;
        for (const Trial& t : profile) out.inclinationProfile.push_back(angleTrialOf(t));
        std::sort(out.inclinationProfile.begin(), out.inclinationProfile.end(),
                  [](const AngleTrial& x, const AngleTrial& y) {
                      return x.inclinationDeg < y.inclinationDeg;
                  });
        std::sort(out.orientationProfile.begin(), out.orientationProfile.end(),
                  [](const AngleTrial& x, const AngleTrial& y) {
                      return x.orientationDeg < y.orientationDeg;
                  });
        intervalFromProfile(out, levels[std::size_t(profileLevel)], profileLevel, s, true);
    }
    if (out.inclinationProfile.empty()) out.inclinationLowDeg = out.inclinationHighDeg = inclination;

    // The end of the axis toward the viewer (orientation o or o + 180°; equivalently i or
    // 180° − i): the same first image, not the same visible one. Both ends' visible stages are
    // fitted at the end level from zero, with the prior settings.endTvWeight on the free map
    // (without it the free map fits the noise at either end alike), and the lower χ² wins.
    const bool searchEnd = s.bothAxisEnds && !s.orientationDeg && inclination < 90.0;
    if (searchEnd) {
        setAngles(inclination, orientation);
        if (!firstMap) {
            firstMap = trialFit.first(coarsest, 0, nullptr).firstMap;
            firstMapLevel = 0;
        }
        Trial t;
        t.inclination = inclination;
        t.orientation = wrapDegrees(orientation);
        t.level = firstMapLevel;
        t.fit.firstMap = *firstMap;
        const std::vector<Trial> ends = endTrials(t, endLevel);
        const int chosenEnd = ends[1].chi2 < ends[0].chi2 ? 1 : 0;
        const Trial& c = ends[std::size_t(chosenEnd)];
        const Trial& o = ends[std::size_t(1 - chosenEnd)];
        out.chosenEnd = angleTrialOf(c);
        out.otherEnd = angleTrialOf(o);
        out.otherEnd->deltaChi2 = o.chi2 - c.chi2;
        orientation = c.orientation;
        if (chosenEnd == 1) *firstMap = flippedZ(*firstMap);
        visibleStart = c.fit.nebula;
        flipFirst = chosenEnd == 1;
        endTrial = c;
        phase("axis ends");
    }

    // The inclination from the visible image (settings.inclinationFromVisible, off by
    // default; docs/reconstruct.md "Angles"). The first image's profile is flat above the
    // lowest inclination it allows, to within its map's own discretisation (measured,
    // noise-free, 64 px: the test set's hourglass at 45° fitted to an RMS of 0.0018-0.0023 of
    // the peak at every inclination from 35° to 90° with one map cell per pixel, to 2e-6 or
    // less from 45° to 90° with two; the bench's pair at 73° to 3.1-3.4e-5 from 73° to 84°),
    // the deprojection's degeneracy (Rybicki 1987: an axisymmetric body seen at i is matched
    // by others at larger inclinations, up to positivity), so its minimum there follows the
    // discretisation, not the truth. The visible image is not symmetric between the near and
    // far sides (forward scattering, the dust's absorption of what lies behind it): its χ²,
    // with the first map fitted at each trial and the end prior on its free map, fitted from
    // zero as the ends' fits are (warm starts from a neighbour's fit ended 100-140 higher in
    // χ² after 40 iterations, with a scatter of 10-20 between trials 0.3° apart: measured,
    // hourglass at 45°), at each scan inclination the first image allows (χ² within
    // k_failedChi2 of its best); the estimate is the vertex of the parabola through the best
    // trial and its two neighbours (a profile likelihood is quadratic about its minimum).
    // Measured on the 18 cases of the test set at 64 px (docs/reconstruct.md): better than the
    // first image's profile on the hourglass and the barrel at 45°, worse on both at 73° and on
    // the ring at 45°, at several times the cost, so off by default.
    if (search && s.inclinationFromVisible && !s.inclinationDeg && !profile.empty()) {
        out.firstProfile = std::move(out.inclinationProfile);
        out.inclinationProfile.clear();
        const Level& lv = levels[std::size_t(endLevel)];
        std::vector<Trial> visibleTrials;
        if (endTrial) visibleTrials.push_back(*endTrial);
        const auto firstMapAt = [&](double inc) {
            const Trial* f = nullptr;
            for (const Trial& t : profile)
                if (std::abs(t.inclination - inc) < 1e-9) f = &t;
            if (!f) {
                profileTrial(inc);
                f = &profile.back();
            }
            return flipFirst ? flippedZ(f->fit.firstMap) : f->fit.firstMap;
        };
        // Each trial's first map refitted with the final fit's TV prior (settings.firstTvWeight)
        // before the visible stage: without it the map fits the first image's noise where the
        // projection leaves it free (the missing cone, wide at 45°), and the visible profile
        // follows that noise (measured: the barrel at 45°, 64 px, found at 52.4° with the
        // scan's maps, at 47.4° with an interval of 44.9-47.4° with the prior's).
        ReconstructionSettings tvSettings = trialSettings;
        tvSettings.tvWeight = s.tvWeight + s.firstTvWeight;
        SequentialFit tvFirst(levels, pipeline, tvSettings, out.evaluations);
        const auto visibleTrial = [&](double inc) {
            const Map raw = firstMapAt(inc);  // (a new first trial sets the angles)
            setAngles(inc, orientation);
            const Map m = tvFirst.first(profileLevel, profileLevel, &raw).firstMap;
            Trial u;
            u.inclination = inc;
            u.orientation = wrapDegrees(orientation);
            u.level = endLevel;
            u.fit = endFit.visible(coarsest, endLevel, m, nullptr);
            u.chi2 = visibleChi2(lv, u.fit.visibleLoss);
            if (s.progress)
                s.progress({"visible i=" + std::to_string(inc).substr(0, 5), endLevel, levelCount,
                            lv.geometry.width, lv.geometry.height, 0, u.chi2});
            visibleTrials.push_back(std::move(u));
        };
        double firstBest = std::numeric_limits<double>::infinity();
        for (const Trial& t : profile) firstBest = std::min(firstBest, t.chi2);
        for (const Trial& t : std::vector<Trial>(profile))
            if (t.chi2 <= firstBest + k_failedChi2 &&
                !(endTrial && std::abs(t.inclination - endTrial->inclination) < 1e-9))
                visibleTrial(t.inclination);
        std::sort(visibleTrials.begin(), visibleTrials.end(),
                  [](const Trial& x, const Trial& y) { return x.inclination < y.inclination; });
        // Warm starts from the neighbours where a trial's fit stopped short: a profile
        // likelihood is the minimum over the free map at each angle, so a trial above the chord
        // of its two neighbours by more than the interval's Δχ² (settings.chi2Threshold) is
        // fitted again from each neighbour's fit, and the lower χ² kept (measured: fits from
        // zero that ended 50-300 in χ² above both neighbours, at the budget). Repeated until
        // no trial changes, at most settings.profileWarmPasses times.
        {
            ReconstructionSettings warmSettings = endSettings;
            SequentialFit warmFit(levels, pipeline, warmSettings, out.evaluations);
            for (int pass = 0; pass < s.profileWarmPasses; ++pass) {
                bool changed = false;
                for (std::size_t k = 1; k + 1 < visibleTrials.size(); ++k) {
                    const Trial &lo = visibleTrials[k - 1], &hi = visibleTrials[k + 1];
                    Trial& t = visibleTrials[k];
                    const double f = (t.inclination - lo.inclination) /
                                     (hi.inclination - lo.inclination);
                    const double chord = lo.chi2 + f * (hi.chi2 - lo.chi2);
                    if (t.chi2 <= chord + s.chi2Threshold) continue;
                    for (const Trial* from : {&lo, &hi}) {
                        setAngles(t.inclination, orientation);
                        SequentialFit::Result r =
                            warmFit.visible(endLevel, endLevel, t.fit.firstMap, &from->fit.nebula);
                        const double c = visibleChi2(lv, r.visibleLoss);
                        if (c < t.chi2 - s.convergenceChi2) {
                            t.fit = std::move(r);
                            t.chi2 = c;
                            changed = true;
                        }
                    }
                }
                if (!changed) break;
            }
        }
        std::size_t b = 0;
        for (std::size_t k = 1; k < visibleTrials.size(); ++k)
            if (visibleTrials[k].chi2 < visibleTrials[b].chi2) b = k;
        // The best trial and its neighbours continued with the final fit's budget
        // (settings.maxIterations), each from its own fit: the parabola's three points
        // converged alike.
        if (s.profileRefineIterations > 0) {
            ReconstructionSettings refineSettings = endSettings;
            refineSettings.maxIterations = s.profileRefineIterations;
            SequentialFit refineFit(levels, pipeline, refineSettings, out.evaluations);
            const std::size_t lo = b > 0 ? b - 1 : b,
                              hi = std::min(b + 1, visibleTrials.size() - 1);
            for (std::size_t k = lo; k <= hi; ++k) {
                Trial& t = visibleTrials[k];
                setAngles(t.inclination, orientation);
                t.fit = refineFit.visible(endLevel, endLevel, t.fit.firstMap, &t.fit.nebula);
                t.chi2 = visibleChi2(lv, t.fit.visibleLoss);
            }
            b = lo;
            for (std::size_t k = lo + 1; k <= hi; ++k)
                if (visibleTrials[k].chi2 < visibleTrials[b].chi2) b = k;
        }
        double vertex = visibleTrials[b].inclination;
        if (b > 0 && b + 1 < visibleTrials.size()) {
            // The parabola's vertex through three points (x_k, f_k), unequal spacing allowed.
            const double x0 = visibleTrials[b - 1].inclination, x1 = vertex,
                         x2 = visibleTrials[b + 1].inclination;
            const double f0 = visibleTrials[b - 1].chi2, f1 = visibleTrials[b].chi2,
                         f2 = visibleTrials[b + 1].chi2;
            const double num =
                (x1 - x0) * (x1 - x0) * (f1 - f2) - (x1 - x2) * (x1 - x2) * (f1 - f0);
            const double den = (x1 - x0) * (f1 - f2) - (x1 - x2) * (f1 - f0);
            if (den != 0.0) vertex = std::clamp(x1 - 0.5 * num / den, x0, x2);
        }
        for (const Trial& t : visibleTrials) out.inclinationProfile.push_back(angleTrialOf(t));
        intervalFromProfile(out, lv, endLevel, s, false);
        const Trial& vb = visibleTrials[b];
        inclination = vertex;
        // The interval is the trials' (interpolated); the vertex, between two of them, is kept
        // inside it.
        out.inclinationLowDeg = std::min(out.inclinationLowDeg, vertex);
        out.inclinationHighDeg = std::max(out.inclinationHighDeg, vertex);
        firstMap = std::abs(vertex - vb.inclination) < 1e-9 ? vb.fit.firstMap : firstMapAt(vertex);
        firstMapLevel = std::abs(vertex - vb.inclination) < 1e-9 ? endLevel : profileLevel;
        visibleStart = vb.fit.nebula;
        if (endTrial && vertex < 90.0 - 1e-9) {
            // The ends compared again at the estimate: compared at a scan trial 2-3° from the
            // truth they can swap (measured: the ring and lobes at 73°, o 130°, 64 px: the
            // other end preferred by Δχ² 304 at the scan's best).
            const Map atVertex = flipFirst ? flippedZ(firstMapAt(vertex)) : firstMapAt(vertex);
            Trial t;
            t.inclination = vertex;
            t.orientation = wrapDegrees(profileOrientation);
            t.level = profileLevel;
            t.fit.firstMap = atVertex;
            const std::vector<Trial> ends = endTrials(t, endLevel);
            const std::size_t e = ends[1].chi2 < ends[0].chi2 ? 1 : 0;
            out.chosenEnd = angleTrialOf(ends[e]);
            out.otherEnd = angleTrialOf(ends[1 - e]);
            out.otherEnd->deltaChi2 = ends[1 - e].chi2 - ends[e].chi2;
            orientation = ends[e].orientation;
            firstMap = e == 1 ? flippedZ(atVertex) : atVertex;
            firstMapLevel = profileLevel;
            visibleStart = ends[e].fit.nebula;
        }
        phase("visible profile");
    }
    setAngles(inclination, wrapDegrees(orientation));

    // The full coarse-to-fine reconstruction at the chosen angles: stage 1 from the profile's
    // converged map (else from zero), stage 2 from the chosen end's fit (else from zero).
    // The first image's map with total variation settings.firstTvWeight (+ tvWeight): where
    // the data leave it free (an axisymmetric projection misses a cone of its Fourier
    // transform about the axis, of half-angle 90° − i: wide at 45°), the smoothest map is kept
    // rather than one fitted to the noise (measured: gas L2 0.38 → 0.07-0.14 at 45°, 64 px).
    ReconstructionSettings firstSettings = s;
    firstSettings.tvWeight = s.tvWeight + s.firstTvWeight;
    SequentialFit finalFirst(levels, pipeline, firstSettings, out.evaluations);
    SequentialFit finalFit(levels, pipeline, s, out.evaluations);
    // Finer than the end level the visible stage continues the chosen end's fit with its own
    // budget (settings.finalVisibleIterations); at the end level itself it is not refitted.
    ReconstructionSettings finerSettings = s;
    finerSettings.maxIterations = std::min(s.maxIterations, s.finalVisibleIterations);
    SequentialFit finerFit(levels, pipeline, finerSettings, out.evaluations);
    SequentialFit::Result first = firstMap ? finalFirst.first(firstMapLevel, 0, &*firstMap)
                                           : finalFirst.first(coarsest, 0, nullptr);
    if (!visibleStart) {
        // As the ends' fits: from zero with the end prior, then without it. Fitted from zero
        // without a prior the visible stage can settle in thin dust lit by a star a thousand
        // times too bright (measured: hourglass at 73°, 64 px, Φ = 3567 for 4.5, visible RMS
        // 0.052 against the truth's 0.011); the prior's fit starts it in the right valley.
        setAngles(inclination, wrapDegrees(orientation));
        visibleStart = endFit.visible(coarsest, endLevel, first.firstMap, nullptr).nebula;
        setAngles(inclination, wrapDegrees(orientation));
    }
    SequentialFit::Result fit = endLevel > 0
                                    ? finerFit.visible(endLevel - 1, 0, first.firstMap, &*visibleStart)
                                    : finalFit.visible(0, 0, first.firstMap, &*visibleStart);
    Nebula neb = fit.nebula;
    out.converged = first.converged && fit.converged;
    phase("final fit");
    if (pipeline == Pipeline::JointRadio || pipeline == Pipeline::JointInfrared) {
        const Stage joint = jointStage(pipeline);
        StageProblem problem(neb, levels[0], joint, s, 0, levelCount, out.evaluations);
        problem.run(s.jointIterations);
    }
    out.nebula = neb;
    out.geometry = levels[0].geometry;
    const RayPlan plan(neb, levels[0].geometry, s.march);
    out.first = fitOf(neb, levels[0], plan, true, isRadio(pipeline));
    out.visible = fitOf(neb, levels[0], plan, false, isRadio(pipeline));
    return out;
}

}  // namespace dustdome::reconstruct
