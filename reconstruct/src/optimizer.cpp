#include "dustdome/reconstruct/optimizer.h"

#include "dustdome/base/check.h"
#include "dustdome/base/error.h"

#include <LBFGSB.h>
#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numbers>
#include <stdexcept>

namespace dustdome::reconstruct {

namespace {

constexpr double k_degree = std::numbers::pi / 180.0;

// The working units: the map spans r ∈ [0, 1], z ∈ [-1, 1], the image's larger side 2.
constexpr double k_extent = 1.0;

// Reference sizes of the scalars, so that the optimizer's variables are all of order one: with
// dust of unit depth per unit length at ρ = 0.5, p ≈ 0.5 and Φ = 40 the scattered light per unit
// length is ≈ 0.5/(2π) · 40/(4π 0.25) ≈ 1, as bright as unit emission (forward_model.h).
constexpr double k_starReference = 40.0;

struct Level {
    ObservedImage first, visible;
    ImageGeometry geometry;
    int nr = 0, nz = 0;
};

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
                               int mapCellsPerPixel) {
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
    double objective = 0.0;
    double firstLoss = 0.0, visibleLoss = 0.0;  // per pixel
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
          m_pixels(double(level.geometry.width) * double(level.geometry.height)) {}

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

    Eigen::VectorXd pack() const {
        Eigen::VectorXd x(size());
        Eigen::Index k = 0;
        if (m_stage.freeGas) packMap(m_neb.gas, x, k);
        if (m_stage.freeDust) packMap(m_neb.dust, x, k);
        if (m_stage.freeEmissionScale) x[k++] = m_neb.scalars.emissionScale;
        if (m_stage.freeDustScale) x[k++] = m_neb.scalars.dustScale;
        if (m_stage.freeStar) x[k++] = m_neb.scalars.starLuminosity / k_starReference;
        return x;
    }
    void unpack(const Eigen::VectorXd& x) {
        Eigen::Index k = 0;
        if (m_stage.freeGas) unpackMap(m_neb.gas, x, k);
        if (m_stage.freeDust) unpackMap(m_neb.dust, x, k);
        if (m_stage.freeEmissionScale) m_neb.scalars.emissionScale = x[k++];
        if (m_stage.freeDustScale) m_neb.scalars.dustScale = x[k++];
        if (m_stage.freeStar) m_neb.scalars.starLuminosity = x[k++] * k_starReference;
    }
    Eigen::Index size() const {
        Eigen::Index n = 0;
        if (m_stage.freeGas) n += mapVariables(m_neb.gas);
        if (m_stage.freeDust) n += mapVariables(m_neb.dust);
        n += m_stage.freeEmissionScale + m_stage.freeDustScale + m_stage.freeStar;
        return n;
    }
    Eigen::VectorXd lowerBounds() const {
        Eigen::VectorXd lb = Eigen::VectorXd::Zero(size());
        // The scale of a fixed map must stay positive, or its map would be switched off.
        Eigen::Index k =
            size() - (m_stage.freeEmissionScale + m_stage.freeDustScale + m_stage.freeStar);
        if (m_stage.freeEmissionScale) lb[k++] = 1e-6;
        if (m_stage.freeDustScale) lb[k++] = 1e-6;
        return lb;
    }

    // The objective: Σ_images Σ w r² / (2 P) (P pixels at this level) + TV on the free maps.
    double operator()(const Eigen::VectorXd& x, Eigen::VectorXd& grad) {
        unpack(x);
        const std::size_t cells = m_neb.gas.size();
        std::vector<double> gGas(cells, 0.0), gDust(cells, 0.0);
        double gE = 0.0, gD = 0.0, gS = 0.0;
        StageResult r;
        const MarchOptions& march = m_settings.march;
        if (m_stage.fitFirst) {
            Nebula e;
            e.gas = m_stage.firstTracesGas ? m_neb.gas : m_neb.dust;
            e.scalars.emissionScale = 1.0;
            const LossAndGradient lg =
                lossAndGradient(e, m_level.geometry, ModelTerms::EmissionOnly, m_level.first.values,
                                m_level.first.weights, march);
            r.firstLoss = lg.loss / m_pixels;
            auto& target = m_stage.firstTracesGas ? gGas : gDust;
            for (std::size_t i = 0; i < cells; ++i) target[i] += lg.gradient.gas[i] / m_pixels;
        }
        if (m_stage.fitVisible) {
            const LossAndGradient lg =
                lossAndGradient(m_neb, m_level.geometry, ModelTerms::Full, m_level.visible.values,
                                m_level.visible.weights, march);
            r.visibleLoss = lg.loss / m_pixels;
            for (std::size_t i = 0; i < cells; ++i) {
                gGas[i] += lg.gradient.gas[i] / m_pixels;
                gDust[i] += lg.gradient.dust[i] / m_pixels;
            }
            gE = lg.gradient.emissionScale / m_pixels;
            gD = lg.gradient.dustScale / m_pixels;
            gS = lg.gradient.starLuminosity / m_pixels;
        }
        double f = r.firstLoss + r.visibleLoss;
        if (m_settings.tvWeight > 0.0) {
            if (m_stage.freeGas)
                f += totalVariation(m_neb.gas, m_settings.tvEpsilon, &gGas, m_settings.tvWeight);
            if (m_stage.freeDust)
                f += totalVariation(m_neb.dust, m_settings.tvEpsilon, &gDust, m_settings.tvWeight);
        }
        grad.resize(size());
        Eigen::Index k = 0;
        if (m_stage.freeGas) packGradient(m_neb.gas, gGas, grad, k);
        if (m_stage.freeDust) packGradient(m_neb.dust, gDust, grad, k);
        if (m_stage.freeEmissionScale) grad[k++] = gE;
        if (m_stage.freeDustScale) grad[k++] = gD;
        if (m_stage.freeStar) grad[k++] = gS * k_starReference;
        ++m_evaluations;
        ++m_stageEvaluations;
        // The solver sees f / f_ref with f_ref = 1e-6 of the stage's first objective, so that
        // LBFGSpp's delta test |f_{k-past} - f_k| < delta max(1, |f|) is relative to f down to a
        // millionth of where the stage began (per-pixel losses of 1e-7 would otherwise stop it
        // at 1e-8 absolute, a percent of the loss).
        if (m_fScale == 0.0) m_fScale = f > 0.0 ? 1.0 / (1e-6 * f) : 1.0;
        if (f < m_best.objective || m_bestX.size() == 0) {
            r.objective = f;
            m_best = r;
            m_bestX = x;
        }
        if (m_settings.progress)
            m_settings.progress({m_stage.name, m_levelIndex, m_levels, m_level.geometry.width,
                                 m_level.geometry.height, m_stageEvaluations, f});
        grad *= m_fScale;
        return f * m_fScale;
    }

    StageResult run(int maxIterations) {
        Eigen::VectorXd x = pack();
        const Eigen::VectorXd lb = lowerBounds();
        const Eigen::VectorXd ub =
            Eigen::VectorXd::Constant(x.size(), std::numeric_limits<double>::infinity());
        LBFGSpp::LBFGSBParam<double> param;
        param.m = 10;
        param.max_iterations = maxIterations;
        param.epsilon = 1e-10;
        param.epsilon_rel = 1e-10;
        param.past = 3;
        param.delta = 1e-8;  // stop when three iterations gain less than 1e-8 of the loss
        param.max_linesearch = 30;
        LBFGSpp::LBFGSBSolver<double> solver(param);
        double fx = 0.0;
        try {
            solver.minimize(*this, x, fx, lb, ub);
        } catch (const std::exception&) {
            // The line search gave up (a flat or rounding-limited objective): keep the best
            // point evaluated so far, which is what the optimizer would have returned.
        }
        if (m_bestX.size() > 0) unpack(m_bestX);
        return m_best;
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
    double m_fScale = 0.0;
    StageResult m_best{std::numeric_limits<double>::infinity(), 0.0, 0.0};
    Eigen::VectorXd m_bestX;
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

// The sequential pipeline over levels [coarsest, finest] (indices into `levels`), each stage
// coarse to fine. Returns the per-pixel losses of the last level.
StageResult runPipeline(Nebula& neb, std::vector<Level>& levels, int coarsest, int finest,
                        Pipeline pipeline, const ReconstructionSettings& s, int& evaluations) {
    StageResult last;
    const std::vector<Stage> stages = stagesOf(pipeline);
    Nebula fine = neb;  // the first stage's map at the finest level, kept for the second stage
    for (std::size_t si = 0; si < stages.size(); ++si) {
        for (int l = coarsest; l >= finest; --l) {
            const Level& lv = levels[std::size_t(l)];
            if (si == 0 && l == coarsest) {
                neb = initialNebula(lv, s.optics);
            } else if (si == 1 && l == coarsest) {
                // The first stage's map, brought down to the coarsest level.
                neb.gas = fine.gas.resampled(lv.nr, lv.nz);
                neb.dust = fine.dust.resampled(lv.nr, lv.nz);
            } else {
                resampleTo(neb, lv);
                if (si == 1) {
                    // The fixed map at this level's resolution from the first stage's result.
                    if (stages[si].freeDust)
                        neb.gas = fine.gas.resampled(lv.nr, lv.nz);
                    else
                        neb.dust = fine.dust.resampled(lv.nr, lv.nz);
                }
            }
            StageProblem problem(neb, lv, stages[si], s, l, int(levels.size()), evaluations);
            last = problem.run(s.maxIterations);
        }
        if (si == 0) fine = neb;
    }
    // The loss of both images at the last level, per pixel, for the angle trials.
    const Level& lv = levels[std::size_t(finest)];
    const bool radio = pipeline == Pipeline::Radio || pipeline == Pipeline::JointRadio;
    const double pixels = double(lv.geometry.width) * double(lv.geometry.height);
    Nebula e;
    e.gas = radio ? neb.gas : neb.dust;
    last.firstLoss = lossAndGradient(e, lv.geometry, ModelTerms::EmissionOnly, lv.first.values,
                                     lv.first.weights, s.march)
                         .loss /
                     pixels;
    last.visibleLoss = lossAndGradient(neb, lv.geometry, ModelTerms::Full, lv.visible.values,
                                       lv.visible.weights, s.march)
                           .loss /
                       pixels;
    return last;
}

ImageFit fitOf(const Nebula& neb, const Level& lv, bool first, bool firstTracesGas,
               const MarchOptions& march) {
    ImageFit f;
    LossAndGradient lg;
    if (first) {
        Nebula e;
        e.gas = firstTracesGas ? neb.gas : neb.dust;
        lg = lossAndGradient(e, lv.geometry, ModelTerms::EmissionOnly, lv.first.values,
                             lv.first.weights, march);
    } else {
        lg = lossAndGradient(neb, lv.geometry, ModelTerms::Full, lv.visible.values,
                             lv.visible.weights, march);
    }
    f.loss = lg.loss;
    f.rms = lg.weightSum > 0.0 ? std::sqrt(lg.sumSquared / lg.weightSum) : 0.0;
    f.rendered = std::move(lg.rendered);
    return f;
}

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

}  // namespace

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
    std::vector<Level> levels = buildLevels(firstIn, visibleIn, cx, cy, levelCount, inclination,
                                            orientation, s.mapCellsPerPixel);

    // The angle trials: the sequential pipeline at the coarse levels up to searchImageSize.
    int searchFinest = levelCount - 1;
    while (searchFinest > 0 &&
           std::max(levels[std::size_t(searchFinest - 1)].geometry.width,
                    levels[std::size_t(searchFinest - 1)].geometry.height) <= s.searchImageSize)
        --searchFinest;
    // each (inclination, orientation) once: (first, visible) loss per pixel
    std::map<std::pair<double, double>, std::pair<double, double>> trials;
    const auto trial = [&](double inc, double ori) {
        if (const auto it = trials.find({inc, ori}); it != trials.end())
            return it->second.first + it->second.second;
        for (Level& lv : levels) {
            lv.geometry.inclinationDeg = inc;
            lv.geometry.orientationDeg = ori;
        }
        Nebula n;
        ReconstructionSettings quiet = s;
        quiet.progress = nullptr;
        quiet.maxIterations = s.searchIterations;
        const StageResult r =
            runPipeline(n, levels, levelCount - 1, searchFinest, pipeline, quiet, out.evaluations);
        const double loss = r.firstLoss + r.visibleLoss;
        if (s.progress)
            s.progress({"angles i=" + std::to_string(inc).substr(0, 5) +
                            " o=" + std::to_string(ori).substr(0, 6),
                        searchFinest, levelCount, levels[std::size_t(searchFinest)].geometry.width,
                        levels[std::size_t(searchFinest)].geometry.height, 0, loss});
        trials[{inc, ori}] = {r.firstLoss, r.visibleLoss};
        return loss;
    };
    const auto golden = [&](double lo, double hi, const std::function<double(double)>& f,
                            std::vector<std::pair<double, double>>& profile) {
        const double phi = 0.5 * (std::sqrt(5.0) - 1.0);
        double a = lo, b = hi;
        double c = b - phi * (b - a), d = a + phi * (b - a);
        double fc = f(c), fd = f(d);
        profile.push_back({c, fc});
        profile.push_back({d, fd});
        while (b - a > s.angleTolerance) {
            if (fc < fd) {
                b = d;
                d = c;
                fd = fc;
                c = b - phi * (b - a);
                fc = f(c);
                profile.push_back({c, fc});
            } else {
                a = c;
                c = d;
                fc = fd;
                d = a + phi * (b - a);
                fd = f(d);
                profile.push_back({d, fd});
            }
        }
    };
    if (s.refineAngles && !(s.inclinationDeg && s.orientationDeg)) {
        if (!s.orientationDeg) {
            // The covariance's principal axis is the symmetry axis of a bipolar nebula and
            // perpendicular to it for a ring or a disk: try both (at i = 90°).
            const double o90 = orientation > 0.0 ? orientation - 90.0 : orientation + 90.0;
            const double la = trial(inclination, orientation), lb = trial(inclination, o90);
            out.orientationProfile.push_back({inclination, orientation, la});
            out.orientationProfile.push_back({inclination, o90, lb});
            if (lb < la) orientation = o90;
        }
        if (!s.inclinationDeg) {
            std::vector<std::pair<double, double>> prof;
            double best = 90.0, bestLoss = std::numeric_limits<double>::infinity();
            for (double inc = 90.0; inc >= s.inclinationMin - 1e-9; inc -= s.inclinationScanStep) {
                const double l = trial(inc, orientation);
                prof.push_back({inc, l});
                if (l < bestLoss) {
                    bestLoss = l;
                    best = inc;
                }
            }
            golden(
                std::max(s.inclinationMin, best - s.inclinationScanStep),
                std::min(90.0, best + s.inclinationScanStep),
                [&](double inc) { return trial(inc, orientation); }, prof);
            for (const auto& [inc, l] : prof) {
                out.inclinationProfile.push_back({inc, orientation, l});
                if (l < bestLoss) {
                    bestLoss = l;
                    best = inc;
                }
            }
            inclination = best;
        }
        if (!s.orientationDeg) {
            std::vector<std::pair<double, double>> prof;
            golden(
                orientation - 15.0, orientation + 15.0,
                [&](double o) { return trial(inclination, o); }, prof);
            double bestLoss = std::numeric_limits<double>::infinity();
            for (const AngleTrial& t : out.orientationProfile)
                bestLoss = std::min(bestLoss, t.loss);
            for (const auto& [o, l] : prof) {
                out.orientationProfile.push_back({inclination, o, l});
                if (l < bestLoss) {
                    bestLoss = l;
                    orientation = o;
                }
            }
        }
        std::sort(out.inclinationProfile.begin(), out.inclinationProfile.end(),
                  [](const AngleTrial& a, const AngleTrial& b) {
                      return a.inclinationDeg < b.inclinationDeg;
                  });
        // The profile likelihood in χ² (maps and scalars profiled out by each trial's fit):
        // χ² = Σ_images Σ w r² / σ², with σ the background noise at the search level (2x2 means
        // divide it by 2 per level), floored by the smallest residual variance any trial reached
        // (Σ w r² / Σ w), so that noise-free data count the model's own error as their noise.
        const Level& sl = levels[std::size_t(searchFinest)];
        const double pixels = double(sl.geometry.width) * double(sl.geometry.height);
        const double down = std::pow(0.25, searchFinest);  // σ² scale at the search level
        double wFirst = 0.0, wVisible = 0.0;
        for (double w : sl.first.weights) wFirst += w;
        for (double w : sl.visible.weights) wVisible += w;
        double minFirst = std::numeric_limits<double>::infinity(), minVisible = minFirst;
        for (AngleTrial& t : out.inclinationProfile) {
            const auto& l = trials.at({t.inclinationDeg, t.orientationDeg});
            t.firstLoss = l.first;
            t.visibleLoss = l.second;
            minFirst = std::min(minFirst, 2.0 * l.first * pixels / wFirst);
            minVisible = std::min(minVisible, 2.0 * l.second * pixels / wVisible);
        }
        const double varFirst =
            std::max({out.backgroundNoiseFirst * out.backgroundNoiseFirst * down, minFirst, 1e-30});
        const double varVisible = std::max(
            {out.backgroundNoiseVisible * out.backgroundNoiseVisible * down, minVisible, 1e-30});
        out.noiseFirst = std::sqrt(varFirst / down);
        out.noiseVisible = std::sqrt(varVisible / down);
        double bestChi2 = std::numeric_limits<double>::infinity();
        for (AngleTrial& t : out.inclinationProfile) {
            t.deltaChi2 = 2.0 * pixels * (t.firstLoss / varFirst + t.visibleLoss / varVisible);
            if (t.deltaChi2 < bestChi2) {
                bestChi2 = t.deltaChi2;
                inclination = t.inclinationDeg;
            }
        }
        // The trials' own scatter: each trial's fit stops short of its minimum by a random
        // amount, seen as the differences of χ² between trials less than 2° apart (the golden
        // section's last points, where the true profile changes by far less). With s their RMS
        // over √2 (the scatter of one trial), a difference of two trials is uncertain by √2 s;
        // the threshold adds twice that to the noise's Δχ².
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
        for (AngleTrial& t : out.inclinationProfile) {
            t.deltaChi2 -= bestChi2;
            if (t.deltaChi2 <= out.chi2Threshold) {
                out.inclinationLowDeg = std::min(out.inclinationLowDeg, t.inclinationDeg);
                out.inclinationHighDeg = std::max(out.inclinationHighDeg, t.inclinationDeg);
            }
        }
        std::sort(out.orientationProfile.begin(), out.orientationProfile.end(),
                  [](const AngleTrial& a, const AngleTrial& b) {
                      return a.orientationDeg < b.orientationDeg;
                  });
    }
    if (out.inclinationProfile.empty())
        out.inclinationLowDeg = out.inclinationHighDeg = inclination;
    for (Level& lv : levels) {
        lv.geometry.inclinationDeg = inclination;
        lv.geometry.orientationDeg = orientation;
    }

    // The full coarse-to-fine reconstruction at the chosen angles.
    Nebula neb;
    runPipeline(neb, levels, levelCount - 1, 0, pipeline, s, out.evaluations);
    if (pipeline == Pipeline::JointRadio || pipeline == Pipeline::JointInfrared) {
        const Stage joint = jointStage(pipeline);
        StageProblem problem(neb, levels[0], joint, s, 0, levelCount, out.evaluations);
        problem.run(s.jointIterations);
    }
    const bool radio = pipeline == Pipeline::Radio || pipeline == Pipeline::JointRadio;
    out.nebula = neb;
    out.geometry = levels[0].geometry;
    out.first = fitOf(neb, levels[0], true, radio, s.march);
    out.visible = fitOf(neb, levels[0], false, radio, s.march);
    return out;
}

}  // namespace dustdome::reconstruct
