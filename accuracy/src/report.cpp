#include "dustdome/accuracy/report.h"
#include "dustdome/accuracy/sphere.h"

#include "dustdome/accuracy/gate.h"
#include "dustdome/accuracy/slab.h"
#include "dustdome/base/atomic_file.h"
#include "dustdome/base/error.h"
#include "dustdome/base/format.h"
#include "dustdome/color/config.h"
#include "dustdome/optics/extinction.h"
#include "dustdome/render/auto_quality.h"
#include "dustdome/render/cpu_renderer.h"
#include "dustdome/render/scene_preparer.h"
#include "dustdome/volumes/generator.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <ctime>
#include <map>
#include <memory>
#include <numeric>
#include <set>
#include <sstream>

namespace dustdome::accuracy {

namespace {

// printf-style formatting of one number (a checked format: -Wformat=2 wants it visible).
__attribute__((format(printf, 1, 0))) std::string vfmt(const char* f, ...) {
    char buf[64];
    va_list args;
    va_start(args, f);
    std::vsnprintf(buf, sizeof buf, f, args);
    va_end(args);
    return buf;
}
#define fmt(f, v) vfmt(f, double(v))
std::string pct(double v) {
    return fmt(v < 0.001 ? "%.3f%%" : "%.2f%%", 100.0 * v);
}

std::string slabSection(bool quick, const std::function<void(const std::string&)>& log) {
    struct Row {
        const char* phase;
        double g, a, tau, mu0, R, T;
    };
    const Row rows[] = {{"HG g = 0.75", 0.75, 1.0, 1.0, 1.0, 0.078742, 0.553379},
                        {"HG g = 0.75", 0.75, 1.0, 8.0, 1.0, 0.506418, 0.493247},
                        {"isotropic", 0.0, 0.2, 32.0, 0.1, 0.082661, -1},
                        {"isotropic", 0.0, 1.0, 32.0, 0.1, 0.978453, 0.021548},
                        {"isotropic, semi-infinite", 0.0, 0.6, 200.0, 1.0, 0.15541, -1},
                        {"isotropic, semi-infinite", 0.0, 0.9, 200.0, 1.0, 0.41495, -1}};
    const std::uint64_t photons = quick ? (1u << 17) : (1u << 23);
    std::ostringstream md;
    md << "| phase | a | τ | μ0 | R (MC ± σ) | R ref | R dev | T diffuse (MC ± σ) | T ref | T dev "
          "| R+T+T_direct | s |\n"
       << "|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    for (const Row& r : rows) {
        const optics::HenyeyGreenstein phase(r.g);
        const SlabResult s = simulateSlab(
            {.opticalDepth = r.tau, .albedo = r.a, .phase = &phase, .mu0 = r.mu0}, photons, 1);
        if (log)
            log("slab " + std::string(r.phase) + " tau " + fmt("%g", r.tau) + ": " +
                fmt("%.1f s", s.seconds));
        md << "| " << r.phase << " | " << r.a << " | " << r.tau << " | " << r.mu0 << " | "
           << fmt("%.6f", s.reflected) << " ± " << fmt("%.6f", s.reflectedError) << " | " << r.R
           << " | " << pct(s.reflected / r.R - 1.0) << " | ";
        if (r.T >= 0)
            md << fmt("%.6f", s.transmittedDiffuse) << " ± "
               << fmt("%.6f", s.transmittedDiffuseError) << " | " << r.T << " | "
               << pct(s.transmittedDiffuse / r.T - 1.0) << " | ";
        else
            md << fmt("%.6f", s.transmittedDiffuse) << " | — | — | ";
        md << fmt("%.6f", s.reflected + s.transmittedDiffuse + s.transmittedDirect) << " | "
           << fmt("%.1f", s.seconds) << " |\n";
    }
    md << "\n"
       << photons << " photons per problem (" << (quick ? "the quick count" : "the full count")
       << "); dev = MC / reference − 1. At a = 1 R + T + T_direct = 1 photon by photon.\n";
    return md.str();
}

// Issue 21 items 3 and 5: the uniform sphere's escaping fraction per preset with the object-space
// multiple scattering and with paper 000's hierarchy, against the exact Monte-Carlo (sphere.h).
// Full runs only: the final preset's solutions take tens of seconds on 2 cores.
std::string sphereSection(const std::function<void(const std::string&)>& log) {
    const int grid = 64, image = 128;
    const optics::Rgb k = optics::channelExtinctionRatios(3.1);
    std::ostringstream md;
    md << "The uniform dust sphere of issue 21: radius 0.9 pc in a 2 pc box of " << grid << "³ voxels, "
       << "a star at its centre, a = g = 0.6 (and a = 1), seen whole from 40 pc in " << image << "² pixels "
       << "(`render::renderCpu`); escaping fraction 4πD²F/L in the V band against the sphere's own exact "
          "Monte-Carlo (`accuracy::simulateSphere`, 2^21 photons; it reproduces the published DIRTY values "
          "within 1.1%, accuracy_tests UniformSphere.*). *object*: `quality.multiple_scattering: object`; "
          "*hierarchy* (the default): paper 000 section 4.2 with the automatic levels. "
          "`dustdome bench sphere` gives the same on the GPU at any size.\n\n"
       << "| a | τ | exact | draft object | draft hierarchy | preview object | preview hierarchy | final object "
          "| final hierarchy | final solve s |\n|---|---|---|---|---|---|---|---|---|---|\n";
    struct Case {
        double albedo, tau;
    };
    std::map<double, std::unique_ptr<optics::ScatteringTable>> tables;
    const optics::HenyeyGreenstein hg(0.6);
    for (const Case& c : {Case{0.6, 0.1}, Case{0.6, 0.5}, Case{0.6, 1.0}, Case{0.6, 2.0}, Case{0.6, 5.0}, Case{1.0, 1.0}}) {
        auto& table = tables[c.albedo];
        if (!table) {
            table = std::make_unique<optics::ScatteringTable>(
                optics::computeScatteringTable(sphereTableParams(c.albedo, 0.6, 200000, 5)));
        }
        const double exact = c.albedo == 1.0 ? -std::expm1(-k.g * c.tau)
                                             : simulateSphere({.opticalDepth = k.g * c.tau, .albedo = c.albedo, .phase = &hg},
                                                              1u << 21, 11)
                                                   .escapedScattered;
        md << "| " << c.albedo << " | " << c.tau << " | " << fmt("%.4f", exact);
        double finalSeconds = 0.0;
        for (const scene::QualityPreset preset :
             {scene::QualityPreset::Draft, scene::QualityPreset::Preview, scene::QualityPreset::Final})
            for (const scene::MultipleScattering method : {scene::MultipleScattering::Object, scene::MultipleScattering::Hierarchy}) {
                SphereRenderCase rc;
                rc.opticalDepth = c.tau;
                rc.albedo = c.albedo;
                rc.grid = grid;
                rc.image = image;
                rc.preset = preset;
                rc.method = method;
                const SphereRenderResult r = renderSphereEscape(rc, *table);
                if (preset == scene::QualityPreset::Final && method == scene::MultipleScattering::Object)
                    finalSeconds = r.multipleSeconds;
                md << " | " << fmt("%+.1f%%", 100.0 * (r.escaped[1] / exact - 1.0));
            }
        md << " | " << fmt("%.1f", finalSeconds) << " |\n";
        if (log) log("sphere a " + fmt("%g", c.albedo) + " tau " + fmt("%g", c.tau));
    }
    md << "\nThe hierarchy holds multiple scattering only up to its coarsest voxel (8 voxels at 3 levels) "
          "while this sphere is 29 voxels in radius, and at a = 1 it does not conserve energy; the "
          "object-space source holds every order (docs/rendering.md \"Multiple scattering\").\n";
    return md.str();
}

std::string svgPlot(const std::vector<std::pair<std::string, std::pair<double, double>>>& points,
                    const std::vector<std::pair<std::string, std::pair<double, double>>>& sweep) {
    // Log-log axes: time per frame (ms) against display-image relative RMS error.
    double xmin = 1e30, xmax = 0, ymin = 1e30, ymax = 0;
    for (const auto* set : {&points, &sweep})
        for (const auto& [name, p] : *set) {
            xmin = std::min(xmin, p.first), xmax = std::max(xmax, p.first);
            ymin = std::min(ymin, p.second), ymax = std::max(ymax, p.second);
        }
    const double lx0 = std::floor(std::log10(std::max(xmin, 1e-3))),
                 lx1 = std::ceil(std::log10(std::max(xmax, 1e-3)) + 1e-9);
    const double ly0 = std::floor(std::log10(std::max(ymin, 1e-5)) - 0.3),
                 ly1 = std::ceil(std::log10(std::max(ymax, 1e-5)) + 1e-9);
    const double W = 640, H = 420, L = 70, R = 20, T = 30, B = 50;
    auto X = [&](double v) {
        return L + (std::log10(std::max(v, 1e-3)) - lx0) / std::max(lx1 - lx0, 1.0) * (W - L - R);
    };
    auto Y = [&](double v) {
        return H - B -
               (std::log10(std::max(v, 1e-5)) - ly0) / std::max(ly1 - ly0, 1.0) * (H - T - B);
    };
    std::ostringstream s;
    s << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << W << "\" height=\"" << H
      << "\" font-family=\"sans-serif\" font-size=\"12\">\n";
    s << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
    s << "<text x=\"" << W / 2
      << "\" y=\"18\" text-anchor=\"middle\">Fast renderer: display-image error vs CPU time per "
         "frame (mean over scenes)</text>\n";
    for (double e = lx0; e <= lx1; e += 1) {
        s << "<line x1=\"" << X(std::pow(10, e)) << "\" y1=\"" << T << "\" x2=\""
          << X(std::pow(10, e)) << "\" y2=\"" << H - B << "\" stroke=\"#ddd\"/>\n";
        s << "<text x=\"" << X(std::pow(10, e)) << "\" y=\"" << H - B + 16
          << "\" text-anchor=\"middle\">" << fmt("%g", std::pow(10, e)) << "</text>\n";
    }
    for (double e = ly0; e <= ly1; e += 1) {
        s << "<line x1=\"" << L << "\" y1=\"" << Y(std::pow(10, e)) << "\" x2=\"" << W - R
          << "\" y2=\"" << Y(std::pow(10, e)) << "\" stroke=\"#ddd\"/>\n";
        s << "<text x=\"" << L - 6 << "\" y=\"" << Y(std::pow(10, e)) + 4
          << "\" text-anchor=\"end\">" << fmt("%g", 100 * std::pow(10, e)) << "%</text>\n";
    }
    s << "<text x=\"" << W / 2 << "\" y=\"" << H - 12
      << "\" text-anchor=\"middle\">time per frame (ms, CPU renderer, report resolution)</text>\n";
    s << "<text x=\"16\" y=\"" << H / 2 << "\" transform=\"rotate(-90 16 " << H / 2
      << ")\" text-anchor=\"middle\">relative RMS error (display)</text>\n";
    // The knob rows grey and small, the presets (what users get) red.
    for (const auto& [name, p] : sweep)
        s << "<circle cx=\"" << X(p.first) << "\" cy=\"" << Y(p.second)
          << "\" r=\"3\" fill=\"#999\"/><text x=\"" << X(p.first) + 5 << "\" y=\""
          << Y(p.second) + 14 << "\" fill=\"#777\" font-size=\"10\">" << name << "</text>\n";
    for (const auto& [name, p] : points)
        s << "<circle cx=\"" << X(p.first) << "\" cy=\"" << Y(p.second)
          << "\" r=\"5\" fill=\"#c33\"/><text x=\"" << X(p.first) + 7 << "\" y=\""
          << Y(p.second) - 6 << "\" fill=\"#a22\">" << name << "</text>\n";
    s << "</svg>\n";
    return s.str();
}

}  // namespace

namespace {

const char* const k_metricNames[4] = {"R", "V", "B", "display"};

// floorText: the smallest bound of the run, as the section states it.
std::string gateSection(const AccuracyMeasurements& run, const std::optional<GateResult>& gate,
                        const std::vector<std::pair<std::string, GateResult>>& faults,
                        const std::string& floorText) {
    std::ostringstream md;
    md << "## The gate\n\n"
       << "`dustdome accuracy report --check BASELINE` compares every error of this run (every "
          "scene × configuration, the R, V, B and display errors) with a committed baseline "
          "and fails (exit status 1) when one grows by more than the reference's noise allows. "
          "CI runs it at the quick sizes against `accuracy/baseline/quick.json` (the CTest "
          "`accuracy_gate`); this page is regenerated against `accuracy/baseline/full.json`. "
          "The code is accuracy/include/dustdome/accuracy/gate.h.\n\n"
       << "**What moves a measured error.** The fast renderer is deterministic; the reference r = "
          "t + n is the truth t plus Monte-Carlo noise n, independent between pixels and "
          "channels (a random stream each) with the standard error σ_p the reference reports "
          "per pixel. The measured error E = sqrt(Σ(f − r)²/Σr²) is a smooth function of the "
          "reference values, so to first order (the delta method: Casella & Berger, "
          "*Statistical Inference*, 2nd ed., theorem 5.5.24) its standard deviation is\n\n    "
          "sd(E)² = Σ_p (∂E/∂r_p)² σ_p²,   ∂E/∂r_p = −[(f_p − r_p) + E² r_p] / (E · Σ_q "
          "r_q²)\n\n(differentiate E² = N/D, N = Σ(f − r)², D = Σr²: ∂E²/∂r_p = −2(f_p − "
          "r_p)/D − 2N r_p/D², and ∂E = ∂E²/(2E)). Using the measured residual f − r for the "
          "true one f − t overestimates the first term by Σσ² in expectation, which covers the "
          "second-order term of Gaussian noise, Var(Σ n²) = 2Σσ⁴ (the residual gives 4Σσ⁴), so "
          "the formula is not optimistic when the error is near the noise. The display error "
          "gets the same treatment through the display transform: its slope per pixel and "
          "input channel is the secant of the OCIO transform over the reference's ±1σ, plus "
          "the path through the exposure (0.18 / mean V of the reference). "
          "`ImageError::channelSd` and `displaySd` (accuracy/src/image_error.cpp) compute it "
          "per row.\n\n**The bound.** A row fails when E_now − E_baseline > k · sqrt(sd_now² + "
          "sd_baseline²): the two runs' references are independent draws when the seed differs "
          "(a reseed, or a change in the reference's code), so their difference has the "
          "variance sum. k is the one-sided normal quantile at α/n with α = 1% and n the "
          "number of compared errors (Bonferroni): a run with an unchanged renderer and a "
          "redrawn reference fails anywhere with probability at most 1%. With the baseline's "
          "own seed the reference is the same image bit for bit (deterministic whatever the "
          "thread count, path_tracer.h) and an unchanged renderer reproduces every error "
          "exactly, so the bound then only decides which renderer changes are resolved: a "
          "change whose effect on an error is within the reference's noise passes, whichever "
          "direction it goes. A decrease beyond the bound is reported as an improvement, not a "
          "failure: regenerate the baseline to keep it. No absolute floor is needed: the "
          "smallest bound of this run is "
       << floorText << ".\n\n";
    if (gate) {
        md << "**This run** against `" << gate->baselinePath.generic_string() << "` (made "
           << gate->baselineDate << ", seed " << gate->baselineSeed << "; this run seed "
           << run.seed << "): " << gate->rows.size()
           << " errors compared, k = " << fmt("%.2f", gate->k) << ", **"
           << (gate->passed() ? "passed" : "failed") << "**: " << gate->regressions()
           << " regressions, " << gate->improvements() << " improvements";
        if (!gate->unmatched.empty()) md << ", " << gate->unmatched.size() << " rows unmatched";
        md << ".\n\n";
        std::vector<const GateRow*> sorted;
        for (const GateRow& r : gate->rows) sorted.push_back(&r);
        std::sort(sorted.begin(), sorted.end(), [](const GateRow* a, const GateRow* b) {
            return std::abs(a->z()) > std::abs(b->z());
        });
        md << "The largest changes (in standard deviations):\n\n| scene | configuration | error | "
              "baseline | now | bound | z | verdict |\n|---|---|---|---|---|---|---|---|\n";
        for (std::size_t i = 0; i < sorted.size(); ++i) {
            const GateRow& r = *sorted[i];
            if (i >= 5 && r.verdict == GateVerdict::Within) continue;
            md << "| " << r.scene << " | " << r.config << " | " << r.metric << " | "
               << pct(r.baseline) << " | " << pct(r.now) << " | +" << pct(r.bound) << " | "
               << fmt("%.2f", r.z()) << " | "
               << (r.verdict == GateVerdict::Regression    ? "**regression**"
                   : r.verdict == GateVerdict::Improvement ? "improvement"
                                                           : "within")
               << " |\n";
        }
        for (const std::string& u : gate->unmatched)
            md << "| " << u << " | | | | | | | **unmatched** |\n";
        md << "\n";
    } else {
        md << "**This run** was not compared with a baseline.\n\n";
    }
    md << "**Regenerate the baselines** after a change that moves the errors on purpose (one "
          "command each; the second also rewrites this page):\n\n    build/bin/dustdome "
          "accuracy report --quick --out build/accuracy-quick/accuracy.md --write-baseline "
          "accuracy/baseline/quick.json\n    build/bin/dustdome accuracy report --check "
          "accuracy/baseline/full.json --write-baseline accuracy/baseline/full.json\n\nThe "
          "second compares with the old baseline before it replaces it, so this page then "
          "records what the change did.\n\n";
    md << "### What the gate catches\n\n"
          "Each of these deliberate faults is applied to this run's fast renderer (its scene "
          "or settings, the references unchanged: `MeasureOptions::perturbFast`) and the "
          "result checked against this run with the bound above (`accuracy::gateFaults`, "
          "accuracy/src/gate.cpp). With `--check` the run fails when one of them is not "
          "caught: the gate could then not have failed on it.\n\n| fault | errors beyond the "
          "bound | rows (scene × configuration) | largest growth "
          "|\n|---|---|---|---|\n";
    for (const auto& [name, g] : faults) {
        std::set<std::string> rows;
        const GateRow* worst = nullptr;
        for (const GateRow& r : g.rows) {
            if (r.verdict == GateVerdict::Regression) rows.insert(r.scene + ", " + r.config);
            if (!worst || r.z() > worst->z()) worst = &r;
        }
        md << "| " << name << " | " << g.regressions() << " of " << g.rows.size() << " | "
           << rows.size() << " of " << run.scenes.size() * run.configs.size() << " | ";
        if (worst)
            md << worst->scene << ", " << worst->config << ", " << worst->metric << ": "
               << pct(worst->baseline) << " → " << pct(worst->now)
               << " (z = " << fmt("%.1f", worst->z()) << ")";
        md << " |\n";
    }
    md << "\n";
    return md.str();
}

// The reseed check of the gate's bound (docs/accuracy.md "The bound, checked"): the same fast
// images against `seeds` references drawn with other seeds, at small sizes (16 paths per pixel:
// the regime where a first-order formula is least safe).
std::string reseedSection(int seeds, const std::function<void(const std::string&)>& log) {
    const AccuracySizes small = AccuracySizes::small();
    MeasureCache cache;
    std::vector<AccuracyMeasurements> runs;
    for (int k = 0; k < seeds; ++k) {
        cache.clearReferences();
        MeasureOptions o;
        o.sizes = small;
        o.seed = 1000 * std::uint64_t(k + 1);
        o.cache = &cache;
        runs.push_back(measureAccuracy(o));
    }
    if (log) log("reseed check: " + std::to_string(seeds) + " seeds");
    // Per row and error: the spread of the error over the seeds against the predicted sd (the
    // root mean square of the runs' sds).
    std::vector<double> ratios[4];
    for (std::size_t si = 0; si < runs[0].scenes.size(); ++si)
        for (std::size_t ci = 0; ci < runs[0].configs.size(); ++ci)
            for (int m = 0; m < 4; ++m) {
                double sum = 0, sum2 = 0, pred = 0;
                for (const AccuracyMeasurements& r : runs) {
                    const ImageError& e = r.results[si][ci].error;
                    const double v = m < 3 ? e.channel[m] : e.display,
                                 sd = m < 3 ? e.channelSd[m] : e.displaySd;
                    sum += v, sum2 += v * v, pred += sd * sd;
                }
                const double n = double(runs.size()), mean = sum / n;
                const double observed =
                    std::sqrt(std::max(0.0, (sum2 - n * mean * mean) / (n - 1)));
                pred = std::sqrt(pred / n);
                if (pred > 0) ratios[m].push_back(observed / pred);
            }
    int failures = 0;
    double largest = 0.0;
    std::size_t compared = 0;
    for (std::size_t k = 1; k < runs.size(); ++k) {
        const GateResult g = checkAgainstBaseline(runs[k], runs[0]);
        failures += g.passed() ? 0 : 1;
        compared = g.rows.size();
        for (const GateRow& r : g.rows) largest = std::max(largest, std::abs(r.z()));
    }
    std::ostringstream md;
    md << "### The bound, checked by reseeding\n\n"
       << "The same fast images against " << seeds
       << " references drawn with other seeds, at small sizes (" << small.describe()
       << "): with 16 paths per pixel the noise is least Gaussian and a first-order formula least "
          "safe, so this is the hard case for the larger runs. Per row and error, the spread "
          "of the measured error over the seeds (sample sd) against the predicted sd (root "
          "mean square of the runs' sds):\n\n"
       << "| error | rows | observed / predicted sd: 10th percentile | median | 90th percentile | "
          "largest |\n|---|---|---|---|---|---|\n";
    for (int m = 0; m < 4; ++m) {
        std::vector<double> r = ratios[m];
        std::sort(r.begin(), r.end());
        if (r.empty()) continue;
        auto q = [&](double p) {
            return r[std::min(r.size() - 1, std::size_t(p * double(r.size())))];
        };
        md << "| " << k_metricNames[m] << " | " << r.size() << " | " << fmt("%.2f", q(0.1)) << " | "
           << fmt("%.2f", q(0.5)) << " | " << fmt("%.2f", q(0.9)) << " | " << fmt("%.2f", r.back())
           << " |\n";
    }
    md << "\nA ratio below 1 means the formula is conservative (the measured residual stands in "
          "for the true one, which adds the noise once more). Checked with the gate itself, "
          "each reseeded run against the first: "
       << failures << " of " << (runs.size() - 1)
       << " runs failed (at most 1% expected), largest |z| " << fmt("%.2f", largest) << " over "
       << compared << " errors per run.\n\n";
    return md.str();
}

// The star's own voxel in the inside views (docs/accuracy.md "The camera inside").
std::string insideSection(const AccuracyMeasurements& run,
                          const std::vector<AccuracyConfig>& configs,
                          const std::vector<AccuracySceneSpec>& specs,
                          const std::string& finerGrid) {
    std::ostringstream md;
    // The ranges the text quotes, from this run: inside scenes, the presets draft and final.
    double vLo = INFINITY, vHi = 0, nLo = INFINITY, nHi = 0, dLo = INFINITY, dHi = 0,
           pLo = INFINITY, pHi = 0;
    for (std::size_t si = 0; si < specs.size(); ++si)
        for (std::size_t ci = 0; ci < configs.size(); ++ci) {
            if (!specs[si].inside || !configs[ci].preset) continue;
            const AccuracyMeasurement& m = run.results[si][ci];
            vLo = std::min(vLo, m.error.channel[1]), vHi = std::max(vHi, m.error.channel[1]);
            nLo = std::min(nLo, m.error.noise[1]), nHi = std::max(nHi, m.error.noise[1]);
            dLo = std::min(dLo, m.error.display), dHi = std::max(dHi, m.error.display);
            pLo = std::min(pLo, m.starDisc.peakRatio), pHi = std::max(pHi, m.starDisc.peakRatio);
        }
    md << "## The camera inside: the star's own voxel\n\n"
       << "Seen from inside, the presets' V errors read " << pct(vLo) << " to " << pct(vHi)
       << " against a reference noise of " << pct(nLo) << " to " << pct(nHi)
       << ", while the display error of the same images is " << pct(dLo) << " to " << pct(dHi)
       << ". The per-channel error is a relative RMS, dominated by "
          "the brightest pixels; from inside these are the few pixels whose ray passes the "
          "star within the radius R = 0.62 voxel of its voxel sphere. There the reference has "
          "the line integral of the point source's 1/r², about π/b for a ray passing at "
          "distance b (exact: 2/b · atan(√(R² − b²)/b) through the sphere). Until issue 21 the "
          "fast renderer used the mean of 1/r² over the voxel sphere, 3/R², for every sample "
          "inside it (DESIGN.md \"Illumination\"): a plateau of 6√(R² − b²)/R² instead of the "
          "peak, 0.52 to 0.74 of the reference at the brightest pixel, and 99-100% of final's "
          "squared V error with the object-space source came from the pixels within R (the full "
          "report of 2026-12-18 11:35 UTC: final object 23.1-28.7% V, 10.6-13.4% in 4 × 4 "
          "blocks). The march now integrates 1/r² and the scattering angle over each step near "
          "the star (march_shared.glsl starStepSubsamples; docs/rendering.md \"The star's own "
          "voxel\"): at the brightest pixel the fast renderer gives "
       << fmt("%.2f", pLo) << " to " << fmt("%.2f", pHi)
       << " of the reference. Where the error lies now:\n\n"
       << "| scene | configuration | V error | pixels within R | their share of Σ(f − r)² (V) | V "
          "error, other pixels | noise, other pixels | share of Σ(f − r)² under the star's "
          "image |\n"
          "|---|---|---|---|---|---|---|---|\n";
    for (std::size_t si = 0; si < specs.size(); ++si) {
        if (!specs[si].inside) continue;
        for (std::size_t ci = 0; ci < configs.size(); ++ci) {
            if (!configs[ci].preset || *configs[ci].preset == scene::QualityPreset::Preview)
                continue;
            const AccuracyMeasurement& m = run.results[si][ci];
            const StarDiscError& d = m.starDisc;
            md << "| " << specs[si].name() << " | " << configs[ci].name << " | "
               << pct(m.error.channel[1]) << " ± " << pct(m.error.channelSd[1]) << " | " << d.pixels
               << " of " << run.sizes.imageSize * run.sizes.imageSize << " | "
               << fmt("%.0f%%", 100 * d.shareOfSquaredError) << " | " << pct(d.errorElsewhere)
               << " | " << pct(d.noiseElsewhere) << " | "
               << fmt("%.0f%%", 100 * d.shareUnderStarImage) << " |\n";
        }
    }
    md << "\nThe last column: the part of the squared V error in pixels where the star's own point "
          "image (`drawStars`, on in every preset; off in these measurements, an exact term "
          "both renderers share) is at least 10 times the scattered light, so that a frame "
          "shows the star there.\n\n"
       << finerGrid
       << "Reading it: the pixels within R are where the reference's own noise is largest (the "
          "1/r² of a point source), and where the table's voxel, lit on its surface, stands in "
          "for the star's own voxel, lit from inside; compare their share with the other "
          "pixels' error and noise. In thin dust (τ 0.1) the other pixels' error is about their "
          "noise. In thicker dust a model error remains in the other pixels (the multiple "
          "scattering that draft leaves out and final's levels recover only in part, issue "
          "21).\n\n";
    return md.str();
}

// How many paths the references took per scene, and at what cost (docs/accuracy.md "The
// reference", "Paths per scene").
std::string referencePathsSummary(const AccuracyMeasurements& run) {
    const AccuracySizes& sizes = run.sizes;
    std::ostringstream t;
    int lo = sizes.samplesPerPixel, hi = sizes.samplesPerPixel;
    for (int n : run.referencePaths) lo = std::min(lo, n), hi = std::max(hi, n);
    t << sizes.samplesPerPixel << " paths per pixel and channel";
    if (sizes.referenceNoiseTarget > 0)
        t << " and more per scene to the noise target, " << lo << " to " << hi
          << " (\"The reference\": paths per scene)";
    t << " (" << fmt("%.0f", run.referenceSeconds) << " s for all scenes)";
    return t.str();
}

std::string referencePathsSection(const AccuracyMeasurements& run) {
    const AccuracySizes& sizes = run.sizes;
    if (!(sizes.referenceNoiseTarget > 0)) return {};
    const double target = sizes.referenceNoiseTarget;
    std::ostringstream md;
    md << "**Paths per scene.** The 3% target is resolved where the reference's V noise in the "
       << k_coarsePixels << " × " << k_coarsePixels
       << " block means (\"Final against the 3% target\") is at most " << shortNumber(100 * target)
       << "%, so each scene's reference is rendered to that noise (`renderReferenceToNoise`, the "
          "measure `referenceNoise` of the block means in V): a first pass of "
       << sizes.samplesPerPixel
       << " paths per pixel and channel with the scene's seed (the image of a fixed-count run), then "
          "passes of the paths that the noise's 1/√n fall says are missing, with 10% to spare "
          "(at least as many as so far, at most 3 times), each with a seed of its own (seed + "
          "scene + 1000 · pass), pooled, until the noise is met, within "
       << sizes.referenceMaxSamples << " paths in all (" << sizes.referenceMaxSamples / sizes.samplesPerPixel
       << " times the first pass). Where even " << sizes.referenceMaxSamples
       << " would not reach it by 1/√n, no paths are spent after the first pass (*out of reach*: "
          "the paths and time the target would take are the first pass's times (noise / "
       << shortNumber(100 * target)
       << "%)²). The noise after each pass (paths: noise):\n\n"
       << "| scene | passes | paths | s | target |\n|---|---|---|---|---|\n";
    for (std::size_t si = 0; si < run.scenes.size(); ++si) {
        md << "| " << run.scenes[si] << " | ";
        const auto& passes = run.referencePasses[si];
        for (std::size_t p = 0; p < passes.size(); ++p)
            md << (p ? ", " : "") << passes[p].first << ": " << pct(passes[p].second);
        md << " | " << run.referencePaths[si] << " | " << fmt("%.0f", run.referenceSceneSeconds[si]) << " | ";
        if (run.referenceOutOfReach[si] && !passes.empty()) {
            const double f = std::pow(passes.back().second / target, 2);
            md << "out of reach: about " << fmt("%.0f", passes.back().first * f) << " paths, "
               << fmt("%.0f", run.referenceSceneSeconds[si] * f / 60.0) << " min";
        } else {
            md << (!passes.empty() && passes.back().second <= target ? "met" : "not met");
        }
        md << " |\n";
    }
    double more = 0.0, first = 0.0;
    for (std::size_t si = 0; si < run.scenes.size(); ++si) {
        if (run.referencePaths[si] > sizes.samplesPerPixel)
            more += run.referenceSceneSeconds[si] * (1.0 - double(sizes.samplesPerPixel) / run.referencePaths[si]);
        first += run.referenceSceneSeconds[si] * double(sizes.samplesPerPixel) / run.referencePaths[si];
    }
    md << "\nThe references took " << fmt("%.0f", run.referenceSeconds) << " s in all, about "
       << fmt("%.0f", first) << " s of them the first passes and " << fmt("%.0f", more)
       << " s the added paths (in proportion to the paths; the shared machine's load varies).\n\n";
    return md.str();
}

// The spheres' escaping fractions (issue 21 item 6): the reference's and each preset's, against
// the sphere's exact Monte-Carlo.
std::string sphereScenesSection(const AccuracyMeasurements& run,
                                const std::vector<AccuracyConfig>& configs,
                                const std::vector<AccuracySceneSpec>& specs) {
    std::ostringstream md;
    md << "## The spheres: escaping fractions against the exact values\n\n"
       << "The sphere scenes' images integrated as `bench sphere` integrates them (sphere.h: 4πD² Σ I Ω "
          "in V, the star's luminosity 1), against the sphere's exact Monte-Carlo "
          "(`accuracy::simulateSphere`, 2^21 photons, the exact sphere rather than its "
       << run.sizes.gridResolution
       << "³ voxels). The reference's own deviation is what the voxelized sphere (trilinear "
          "occupancy) and the images' pixel-centre quadrature cost; the rows' deviations include "
          "it (both renderers sample the pixels' centres, so the images' comparison is not "
          "biased by it, only their sums). *reference, pixel areas*: a second reference whose "
          "paths go through uniform positions over each pixel (`ReferenceSettings::pixelArea`, "
          "as many paths as the scene's reference, its own seeds): its sum has no quadrature "
          "error (accuracy_tests ReferenceRender.PixelAreaGivesTheFluxOfASharpEdgedSource), so "
          "*pixel areas − exact* is the voxelization's and the noise's alone. At g = 0.95 the "
          "forward peak about the star's image is sharper than the pixels (its 4 central pixels "
          "hold about 93% of Σ ref²): there the pixel centres' sum reads about a quarter low and "
          "the pixel areas' does not. ± : the standard errors of the exact value and of the "
          "reference's sum (sample standard errors: the heavy tails of \"The reference\" make "
          "them optimistic).\n\n"
       << "| scene | exact | reference | reference − exact | reference, pixel areas | pixel areas − exact";
    std::vector<std::size_t> presetRows;
    for (std::size_t ci = 0; ci < configs.size(); ++ci)
        if (configs[ci].preset) {
            presetRows.push_back(ci);
            md << " | " << configs[ci].name;
        }
    md << " |\n|---|---|---|---|---|---";
    for (std::size_t i = 0; i < presetRows.size(); ++i) md << "|---";
    md << "|\n";
    for (std::size_t si = 0; si < specs.size(); ++si) {
        if (specs[si].kind != AccuracySceneKind::Sphere) continue;
        const double exact = run.exactEscaped[si];
        md << "| " << specs[si].name() << " | " << fmt("%.4f", exact) << " ± "
           << fmt("%.4f", run.exactEscapedError[si]) << " | " << fmt("%.4f", run.referenceEscaped[si])
           << " ± " << fmt("%.4f", run.referenceEscapedError[si]) << " | "
           << fmt("%+.1f%%", 100.0 * (run.referenceEscaped[si] / exact - 1.0)) << " | "
           << fmt("%.4f", run.areaEscaped[si]) << " ± " << fmt("%.4f", run.areaEscapedError[si]) << " | "
           << fmt("%+.1f%%", 100.0 * (run.areaEscaped[si] / exact - 1.0));
        for (std::size_t ci : presetRows)
            md << " | " << fmt("%+.1f%%", 100.0 * (run.results[si][ci].escaped / exact - 1.0));
        md << " |\n";
    }
    md << "\n";
    return md.str();
}

// Final against issue 21's 3% target, per scene and method, on the coarse comparison
// (k_coarsePixels² block means): resolved where the reference's noise there is at most 1%.
std::string finalTargetSection(const AccuracyMeasurements& run,
                               const std::vector<AccuracyConfig>& configs,
                               const std::vector<AccuracySceneSpec>& specs) {
    std::ostringstream md;
    const int k = k_coarsePixels, n = run.sizes.imageSize / k_coarsePixels;
    md << "## Final against the 3% target\n\n"
       << "Issue 21's target for the final preset, 3%, read on the V error. Per pixel the reference's "
          "noise is the column \"noise (V)\" of the tables above; compared in larger pixels, the "
          "means of "
       << k << " × " << k << " blocks (" << n << "² of them), the noise falls by " << k
       << " where the model's error is smooth over a block, and the reference resolves a few "
          "percent. The measured error is about sqrt(model error² + noise²), so the model error "
          "is estimated as sqrt(max(0, E² − noise²)); a scene resolves the target where its noise "
          "in the larger pixels is at most 1%. From inside, the star's own voxel dominated the V "
          "error until the march integrated the star's 1/r² along its steps (\"The camera "
          "inside\" below); the display error weighs the frame as seen. The references' paths "
          "per scene are chosen for this noise (\"The reference\": paths per scene); *out of "
          "reach*: a scene whose 1% would take more than the report's limit of paths, judged by "
          "its escaping fraction (\"The spheres\").\n\n"
       << "| scene | noise (V), pixels | noise (V), " << k << "×" << k
       << " | reference paths | final hierarchy: V | model | display | final object: V | model | display | object ≤ 3% "
          "|\n|---|---|---|---|---|---|---|---|---|---|---|\n";
    std::size_t fh = 0, fo = 0;
    for (std::size_t ci = 0; ci < configs.size(); ++ci)
        if (configs[ci].preset == scene::QualityPreset::Final)
            (configs[ci].method == scene::MultipleScattering::Object ? fo : fh) = ci;
    int resolved = 0, met = 0;
    for (std::size_t si = 0; si < specs.size(); ++si) {
        const ImageError& h = run.results[si][fh].coarse;
        const ImageError& o = run.results[si][fo].coarse;
        const double noise = o.noise[1];
        auto model = [&](const ImageError& e) {
            return std::sqrt(std::max(0.0, e.channel[1] * e.channel[1] - noise * noise));
        };
        const bool isResolved = noise <= 0.01;
        resolved += isResolved;
        met += isResolved && model(o) <= 0.03;
        md << "| " << specs[si].name() << " | " << pct(run.results[si][fo].error.noise[1]) << " | "
           << pct(noise) << " | " << run.referencePaths[si]
           << (run.referenceOutOfReach[si] ? " (out of reach)" : "") << " | " << pct(h.channel[1]) << " ± " << pct(h.channelSd[1]) << " | "
           << pct(model(h)) << " | " << pct(h.display) << " | " << pct(o.channel[1]) << " ± "
           << pct(o.channelSd[1]) << " | " << pct(model(o)) << " | " << pct(o.display) << " | "
           << (!isResolved ? "not resolved" : model(o) <= 0.03 ? "yes" : "**no**") << " |\n";
    }
    md << "\nResolved (noise at most 1% in the larger pixels): " << resolved << " of " << specs.size()
       << " scenes; final with the object-space source within 3% on " << met << " of them.\n\n";
    // Where the resolved misses' error lies (final object, V, per pixel).
    bool header = false;
    for (std::size_t si = 0; si < specs.size(); ++si) {
        const AccuracyMeasurement& m = run.results[si][fo];
        const double noise = m.coarse.noise[1];
        if (!(noise <= 0.01) || std::sqrt(std::max(0.0, m.coarse.channel[1] * m.coarse.channel[1] - noise * noise)) <= 0.03)
            continue;
        if (!header) md << "Where the resolved misses' error lies (final object, V, per pixel):\n\n";
        header = true;
        md << "- " << specs[si].name() << ": the image's V sum " << fmt("%+.1f%%", 100 * (m.fluxRatio - 1))
           << " of the reference's; " << m.starDisc.pixels << " pixels whose ray passes within R of the star hold "
           << fmt("%.0f%%", 100 * m.starDisc.shareOfSquaredError) << " of the squared error (fast / reference "
           << fmt("%.3f", m.starDisc.peakRatio) << " at the brightest of them); the other pixels' error "
           << pct(m.starDisc.errorElsewhere) << " against their noise " << pct(m.starDisc.noiseElsewhere) << ".\n";
    }
    if (header) md << "\n";
    return md.str();
}

}  // namespace

ReportResult writeAccuracyReport(const ReportOptions& options) {
    const bool quick = options.quick;
    auto log = [&](const std::string& s) {
        if (options.log) options.log(s);
    };
    const auto started = std::chrono::steady_clock::now();
    // Read the baseline first: a missing or foreign file fails before minutes of measurement.
    MeasureOptions mo;
    mo.sizes = quick ? AccuracySizes::quick() : AccuracySizes::full();
    mo.sceneFilter = options.scenes;
    const bool partial = !options.scenes.empty();
    if (partial && !options.writeBaseline.empty())
        throw Error("accuracy report: --write-baseline needs every scene (a baseline of the scenes '" +
                    options.scenes + "' would drop the other rows); leave out --scenes");
    // The scenes this run measures, in the order of accuracyScenes() (throws for a filter that
    // matches none, before minutes of measurement).
    std::vector<AccuracySceneSpec> specs;
    for (std::size_t i : selectedScenes(options.scenes)) specs.push_back(accuracyScenes()[i]);
    std::optional<AccuracyMeasurements> baseline;
    if (!options.checkBaseline.empty()) {
        baseline = readBaseline(options.checkBaseline);
        requireComparableSizes(mo.sizes, baseline->sizes);
        if (partial) {
            // Only the selected scenes' rows are compared.
            AccuracyMeasurements kept = *baseline;
            kept.scenes.clear();
            kept.results.clear();
            for (std::size_t si = 0; si < baseline->scenes.size(); ++si)
                for (const AccuracySceneSpec& spec : specs)
                    if (spec.name() == baseline->scenes[si]) {
                        kept.scenes.push_back(baseline->scenes[si]);
                        kept.results.push_back(baseline->results[si]);
                    }
            baseline = std::move(kept);
        }
    }

    // A partial run leaves out the sections that are not per scene.
    const std::string slabs = partial ? std::string() : slabSection(quick, log);
    const std::string spheres = quick || partial ? std::string() : sphereSection(log);
    mo.seed = options.seed;
    mo.timingRuns = quick ? 1 : 3;
    mo.log = options.log;
    MeasureCache cache;
    mo.cache = &cache;
    const AccuracyMeasurements run = measureAccuracy(mo);
    // What the gate catches: each deliberate fault against this run, on the same references.
    std::vector<std::pair<std::string, GateResult>> faults;
    for (const RendererFault& fault : gateFaults()) {
        MeasureOptions fo = mo;
        fo.timingRuns = 1;
        fo.log = nullptr;
        fo.perturbFast = fault.apply;
        faults.emplace_back(fault.name, checkAgainstBaseline(measureAccuracy(fo), run));
        log("fault \"" + fault.name + "\": " + std::to_string(faults.back().second.regressions()) +
            " regressions");
    }
    const std::vector<AccuracyConfig> configs = accuracyConfigs();
    const AccuracySizes& sizes = run.sizes;

    // The resolution trend of the star's voxel term: the thin inside scene at twice the grid.
    std::string finerGrid;
    if (!partial) {
        const AccuracySceneSpec spec{0.1, false, true};
        auto scene =
            makeAccuracyScene(spec, *cache.table, 2 * sizes.gridResolution, sizes.imageSize);
        const optics::HenyeyGreenstein phase(0.6);
        const ReferenceImage ref =
            renderReference(scene->scene, phase, scene->view,
                            {.samplesPerPixel = sizes.samplesPerPixel, .seed = options.seed + 100});
        const color::DisplayTransform display(color::ColorConfig::builtin(),
                                              {.premultipliedAlpha = false});
        render::MarchSettings draft = render::frameMarchSettings(
            scene::QualityPreset::Draft, scene->scene, scene->view.camera.position);
        draft.drawStars = false;
        const image::Image img = render::renderCpu(scene->scene, scene->view, draft);
        const ImageError e = compareToReference(img, ref, display);
        const StarDiscError d = starDiscError(img, ref, scene->scene, scene->view);
        std::size_t si = 0;
        while (si < specs.size() && specs[si].name() != spec.name()) ++si;
        finerGrid =
            "Halving the voxel (" + spec.name() + " at " +
            std::to_string(2 * sizes.gridResolution) + "³ instead of " +
            std::to_string(sizes.gridResolution) +
            "³, draft, the same image and reference "
            "sizes) halves R: the V error goes from " +
            pct(run.results[si][0].error.channel[1]) + " to " + pct(e.channel[1]) + " ± " +
            pct(e.channelSd[1]) + ", and the pixels within R, now " + std::to_string(d.pixels) +
            ", hold " + fmt("%.0f%%", 100 * d.shareOfSquaredError) +
            " of its squared error; the other pixels' error is " + pct(d.errorElsewhere) +
            " against their noise of " + pct(d.noiseElsewhere) + ".\n\n";
        log("finer grid: " + shortNumber(ref.stats.seconds) + " s");
    }
    const std::string reseed = quick || partial ? std::string() : reseedSection(16, log);

    std::optional<GateResult> gate;
    if (baseline) {
        gate = checkAgainstBaseline(run, *baseline);
        gate->baselinePath = options.checkBaseline;
    }

    std::ostringstream md;
    md << "# Accuracy: the fast renderer against an exact reference\n\n"
       << "Generated by `dustdome accuracy report" << (quick ? " --quick" : "")
       << (options.checkBaseline.empty() ? ""
                                         : " --check " + options.checkBaseline.generic_string())
       << (partial ? " --scenes '" + options.scenes + "'" : std::string())
       << "` (accuracy/src/report.cpp); do not edit by hand. Issues 10 and 17.\n\n";
    if (partial)
        md << "A partial report: only the scenes that match '" << options.scenes
           << "', without the slabs, the uniform sphere, the reseed check and the finer grid.\n\n";
    md << "Run: " << run.date
       << (quick ? ", quick sizes (the CI gate's: noisy numbers)" : ", full sizes") << ": "
       << sizes.describe() << ", reference seed " << run.seed << ".";
    if (gate)
        md << " Checked against `" << options.checkBaseline.generic_string() << "`: **"
           << (gate->passed() ? "passed" : "failed") << "** (\"The gate\").";
    md << "\n\n";

    md << "## The reference\n\n"
       << "`accuracy::renderReference` (accuracy/include/dustdome/accuracy/path_tracer.h) is a CPU "
          "Monte-Carlo volumetric path tracer that solves the full radiative transfer equation "
          "in the scenes the fast renderer takes (`render::RenderScene`): backward paths from "
          "the camera per channel, delta tracking through the trilinear dust grid against a "
          "global majorant, the direct light of every point star gathered along each path segment "
          "up to its next collision by equiangular sampling (Kulla & Fajardo 2012) with "
          "ratio-tracked transmittance to the star, phase sampling by the scene's phase "
          "function, Russian roulette. Point stars can only be reached by connecting to them, "
          "which is why the scheme is backward with next-event estimation rather than forward "
          "photons (which would need a biased density estimate at the camera). It has no step "
          "size, no voxel table, no pyramid: the fast renderer's approximations are what it "
          "measures. Deterministic for a seed whatever the thread count (a random stream per "
          "pixel and channel). "
          "The scheme is argued in the header, path_tracer.h.\n\n"
       << "**Variance near a star.** Next-event estimation from points weighs each by the star's "
          "1/r², whose variance diverges near a point star in 3D (∫ r⁻⁴ · r² dr). With it, "
          "connecting the tentative collisions to the star, the views of dust around its star were "
          "the noisiest: V noise 13-15% at 64 paths and 6.7-7.9% at 256 (the views from outside "
          "6-12% and 3.0-6.4%). Each path segment now gathers the direct light along its whole "
          "line by multiple importance sampling (the balance heuristic: Veach & Guibas 1995) of 8 "
          "stratified uniform positions and 2 stratified equiangular ones (Kulla & Fajardo 2012 "
          "eq. 4-6: s = Δ + b tan θ, θ uniform between the ends' angles, density "
          "b/((θ1 − θ0) r²), which cancels the 1/r²), with the transmittance ratio-tracked on "
          "both sides. Chosen by measurement, V noise at 64 paths (next-event / equiangular alone "
          "up to the next collision / the two split by a ball of an eighth of the box about the "
          "star / this): τ 0.1 outside 6.0 / 24.8 / 6.0 / 4.6%, τ 0.1 inside 13.7 / 16.4 / 9.1 / "
          "5.3%, τ 1 outside 7.0 / 26.7 / 6.9 / 5.5%, τ 10 outside 12.5 / 33.8 / 12.2 / 8.2%, at "
          "2-3 times the reference's time (a quarter of the quick gate's: 225 of 917 s). Equiangular samples alone "
          "miss the bubbles' shells (the star's closest approach lies in the empty bubble); the "
          "uniform ones find them. It is unbiased and clamps nothing: accuracy_tests "
          "ReferenceRender.NextToAStarIsExactSingleScattering checks rays 0.02 to 0.00125 pc from "
          "the star against exact single scattering, whose relative error grows 1.4× and 1.25× "
          "per 4× nearer ray where the 1/r² tail gives 2×. What remains heavy-tailed is the dust "
          "that the star's light reaches only through much dust (the sphere at τ 5, the thick "
          "nebulae): backward paths find the star's surroundings rarely there. Measured (\"Paths "
          "per scene\" below), the spheres at τ 1, τ 5 and τ 1 a 1 would need about 25, 260 and "
          "310 times the first pass's paths for 1% in the block means by the 1/√n fall (which "
          "their heavy tails make optimistic), above the report's limit of paths and 6 to 105 min "
          "each on this machine, so their references stay at the first pass and their escaping light is judged against the "
          "sphere's exact forward Monte-Carlo instead (\"The spheres\"), where the sums over "
          "the image average the pixels' noise away. A sharp forward peak is heavy-tailed too: "
          "at g = 0.95 a few paths that pass close to the star score far above the rest (its "
          "noise estimate rose from the first pass to the second before it fell), so its "
          "target is met only as a sample standard error is.\n\n"
       << referencePathsSection(run);

    if (!slabs.empty())
    md << "## Validation: plane-parallel slabs\n\n"
       << "The same transport kernels (accuracy/src/transport.h) against shared/DESIGN.md's van de "
          "Hulst / DISORT values. CI (`accuracy_tests`, ReferenceSlab.*) runs 2^18-2^19 "
          "photons with 4σ "
          "tolerances.\n\n";
    if (!slabs.empty()) md << slabs << "\n";

    if (!spheres.empty()) md << "## Multiple scattering: the uniform sphere\n\n" << spheres << "\n";

    // The μ grid of the g = 0.95 sphere's table (accuracyTableParams), for the text below.
    struct {
        double theta;
        int bins;
    } forwardPeak;
    {
        const optics::TableGrid g = accuracyTableParams({.tauAcross = 0.1, .kind = AccuracySceneKind::Sphere, .g = 0.95}, sizes).grid;
        forwardPeak = {std::acos(1.0 - g.muEdgeGap), g.muBins};
    }
    md << "## Scenes and method\n\n"
       << "Generated nebulae (paper 000 section 4.3, `volumes::generateNebula`, the bubble "
          "recipe's profile) in a 2 pc box, "
       << sizes.gridResolution
       << "³ voxels, 4 pyramid levels, one star (Φ = (0.8, 1, 1.3)) at the bubble's centre, albedo "
          "0.6, HG g = 0.6, R_V = 3.1. τ across: the mean V-band extinction optical depth "
          "along the box's edge (mean σ_sct/a · 2 pc): 0.1, 1, 10. Smooth: no noise; clumpy: "
          "4 octaves of Perlin fBm, ln density's standard deviation 0.15, 5 cycles per box, no fade at the faces. Outside: perspective 42° from 3.6 pc; "
          "inside: the −z cube face from inside the bubble, 0.2 pc from the star. Images "
       << sizes.imageSize << "² pixels; reference " << referencePathsSummary(run)
       << ". Stars' point images are off in both (an exact term the renderers "
          "share). The fast renderer is `render::renderCpu` (the GPU path's kernel agrees with "
          "it to ~1e-6 on llvmpipe; its resampled table adds at most about one Monte-Carlo "
          "standard error of the table, docs/rendering.md) with the scene preparer's table "
          "grid ("
       << sizes.tableTauRows << " τ rows to τ = 10, 72 μ bins, " << sizes.tablePhotons
       << " photons per row).\n\n"
       << "Spheres (issue 21): the uniform sphere of \"Multiple scattering: the uniform sphere\" "
          "above at the same sizes as the nebulae (radius 0.9 pc in the 2 pc box, the star at its "
          "centre with a luminosity of 1, seen whole from 40 pc): radial τ 0.1, 1, 5 at "
          "a = g = 0.6, τ 1 at a = 1 (every photon that interacts escapes), τ 0.1 at g = 0.95 "
          "(the forward peak of issue 21 item 4), and the half sphere x ≥ 0 at τ 1, whose plane "
          "through the star is a sharp edge seen edge-on (where image-space multiple scattering "
          "adds light). Scenes of other optics than a = g = 0.6 get their own table "
          "(`accuracyTableParams`: 101 rows to τ = 1, on the μ grid the scene preparer gives their phase "
          "function: at g = 0.95 a forward clamp of "
       << fmt("%.2f", forwardPeak.theta * 180.0 / std::numbers::pi) << "° and " << forwardPeak.bins
       << " bins, docs/optics.md \"The forward peak\").\n\n"
       << "Configurations. The rows named after a preset (draft, preview, final) render what users "
          "get: `render::frameMarchSettings(preset, scene, camera)` "
          "(core/render/include/dustdome/render/auto_quality.h), the preset's settings with "
          "the automatic multires rule, the one function that decides a frame's settings, once "
          "with each `quality.multiple_scattering`: *hierarchy* (paper 000 section 4.2) and "
          "*object* (the object-space source, solved for the preset with "
          "`render::multipleScatteringParams` and attached to the scene as the frame pipeline "
          "does; its solution time is the column \"solve s\", once per change of the dust, "
          "stars or optics, not per frame). The report holds both whichever is the default. The "
          "rows \"final step, fixed multires N\" vary one knob of the hierarchy: final's step "
          "and termination with N multires levels forced, whatever the rule would choose.\n\n"
       << "Error: relative RMS over the pixels, sqrt(Σ(fast − ref)²/Σ ref²), per channel (R, V, B "
          "bands) and of the display images (built-in OCIO config, default display and view, "
          "the same exposure for both: the reference's mean V radiance at 0.18). noise: the "
          "reference's own standard error on the same scale, sqrt(Σσ²/Σ ref²); the measured "
          "error is about sqrt(model error² + noise²), so an error near it is not resolved. ± "
          ": the standard deviation of the measured error itself under a redrawn reference "
          "(\"The gate\"). Time: `renderCpu` wall time per frame at this size, median of "
       << mo.timingRuns
       << " runs, on the shared 2-core machine (noisy; compare ratios within this table).\n\n";

    // The smallest bound (for the gate section's claim that no floor is needed).
    double smallestSd = INFINITY;
    for (const auto& row : run.results)
        for (const AccuracyMeasurement& m : row) {
            for (double sd : m.error.channelSd) smallestSd = std::min(smallestSd, sd);
            smallestSd = std::min(smallestSd, m.error.displaySd);
        }
    const double gateK =
        gate ? gate->k : normalQuantileAbove(0.01 / double(4 * specs.size() * configs.size()));
    const std::string floorText = pct(gateK * std::sqrt(2.0) * smallestSd) +
                                  " (k · √2 · the smallest sd, " + pct(smallestSd) +
                                  "), against errors that are reproduced exactly";
    const std::string gateText = gateSection(run, gate, faults, floorText);
    md << gateText << reseed;

    // Per-scene tables.
    md << "## Error per scene and configuration\n\n";
    for (std::size_t si = 0; si < specs.size(); ++si) {
        md << "### " << specs[si].name()
           << "\n\n| configuration | levels | R | V | B | display | noise (V) | ms/frame | solve s "
              "|\n|---|---|---|---|---|---|---|---|---|\n";
        for (std::size_t ci = 0; ci < configs.size(); ++ci) {
            const AccuracyMeasurement& m = run.results[si][ci];
            md << "| " << configs[ci].name << " | " << m.levels << " | " << pct(m.error.channel[0])
               << " ± " << pct(m.error.channelSd[0]) << " | " << pct(m.error.channel[1]) << " ± "
               << pct(m.error.channelSd[1]) << " | " << pct(m.error.channel[2]) << " ± "
               << pct(m.error.channelSd[2]) << " | " << pct(m.error.display) << " ± "
               << pct(m.error.displaySd) << " | " << pct(m.error.noise[1]) << " | "
               << fmt("%.1f", m.ms) << " | "
               << (configs[ci].method == scene::MultipleScattering::Object ? fmt("%.2f", m.solveSeconds)
                                                                           : std::string("—"))
               << " |\n";
        }
        md << "\n";
    }

    md << sphereScenesSection(run, configs, specs) << finalTargetSection(run, configs, specs);

    // Summary per configuration: mean over scenes.
    md << "## Summary: what each preset costs and is worth\n\n| configuration | mean R | mean V | "
          "mean B | mean display | worst display | mean ms/frame "
          "|\n|---|---|---|---|---|---|---|\n";
    std::vector<std::pair<std::string, std::pair<double, double>>> points, sweep;
    auto meanOf = [&](std::size_t ci, bool time) {
        double v = 0;
        for (std::size_t si = 0; si < specs.size(); ++si)
            v += (time ? run.results[si][ci].ms : run.results[si][ci].error.display) /
                 double(specs.size());
        return v;
    };
    for (std::size_t ci = 0; ci < configs.size(); ++ci) {
        double c[3] = {}, worst = 0;
        for (std::size_t si = 0; si < specs.size(); ++si) {
            const AccuracyMeasurement& m = run.results[si][ci];
            for (int k = 0; k < 3; ++k) c[k] += m.error.channel[k] / double(specs.size());
            worst = std::max(worst, m.error.display);
        }
        md << "| " << configs[ci].name << " | " << pct(c[0]) << " | " << pct(c[1]) << " | "
           << pct(c[2]) << " | " << pct(meanOf(ci, false)) << " | " << pct(worst) << " | "
           << fmt("%.1f", meanOf(ci, true)) << " |\n";
        (configs[ci].preset ? points : sweep)
            .push_back({configs[ci].name, {meanOf(ci, true), meanOf(ci, false)}});
    }
    md << "\n![error against time per frame](accuracy-plot.svg)\n\n";

    md << "### What each preset costs and is worth\n\n"
       << "From this run (mean display error, mean CPU time relative to draft), each preset as "
          "`dustdome render` renders it (`render::frameMarchSettings`: never more multires "
          "levels than the preset's).\n\n"
       << "| preset | multiple scattering | step (voxels) | min transmittance | multires levels | "
          "display error | time |\n|---|---|---|---|---|---|---|\n";
    const double draftMs = std::max(meanOf(0, true), 1e-9);
    for (std::size_t ci = 0; ci < configs.size(); ++ci) {
        if (!configs[ci].preset) continue;
        const render::MarchSettings m = render::presetSettings(*configs[ci].preset);
        const bool object = configs[ci].method == scene::MultipleScattering::Object;
        md << "| " << configs[ci].name << " | " << scene::toString(configs[ci].method) << " | "
           << fmt("%g", m.stepVoxels) << " | " << fmt("%g", m.minTransmittance) << " | "
           << (object                  ? std::string("none (the source holds every order)")
               : m.multiresLevels == 0 ? std::string("0")
                                       : "automatic, at most " + std::to_string(m.multiresLevels))
           << " | " << pct(meanOf(ci, false)) << " | " << fmt("%.1fx", meanOf(ci, true) / draftMs)
           << " |\n";
    }
    md << "\nFixed multires levels over-brighten wherever the camera is near a star (the inside "
          "scenes, rows \"final step, fixed multires 2, 3\"): that is why final's levels are "
          "automatic (with the star's 1/r² integrated along each step, a coarse level's star voxel, "
          "which holds the dust of the walls averaged in, is lit by the star's full peak instead "
          "of the plateau 3/R², and these rows grew). Errors that remain at every setting are the "
          "model's (the voxel table's sphere approximation, the pyramid's averaging), not the "
          "march's: step and termination change them by a point or two.\n\n";

    md << "## Automatic multires levels\n\n"
       << "`render::autoMarchSettings` (core/render/include/dustdome/render/auto_quality.h) keeps "
          "multires level i only where the level's weighted voxel scattering depth in the "
          "bluest channel (Σ τ²/Σ τ over the voxels) reaches "
       << render::k_multiresDepthThreshold
       << ": below it the voxel table is linear in τ, a coarse voxel scatters what its fine voxels "
          "do, and the level adds only rectified resampling differences; and only while the "
          "camera is at least "
       << render::k_multiresStarClearance
       << " of the level's voxel edges from every star: closer, the level spreads the star's flux "
          "over voxels as large as the camera's distance to it, the spurious brightening paper "
          "000 section 4.2 warns of (the inside scenes show it at every density). The row "
          "\"final\" above is the result; per scene:\n\n"
       << "| scene | weighted voxel τ_sct (B) level 0 / 1 / 2 / 3 | final's levels "
          "|\n|---|---|---|\n";
    std::size_t finalIndex = 0;
    for (std::size_t ci = 0; ci < configs.size(); ++ci)
        if (configs[ci].preset == scene::QualityPreset::Final &&
            configs[ci].method == scene::MultipleScattering::Hierarchy)
            finalIndex = ci;
    for (std::size_t si = 0; si < specs.size(); ++si) {
        md << "| " << specs[si].name() << " | ";
        for (std::size_t l = 0; l < 4; ++l)
            md << (l ? " / " : "") << fmt("%.3g", run.levelDepth[si][l]);
        md << " | " << run.results[si][finalIndex].levels << " |\n";
    }
    md << "\n";

    if (std::any_of(specs.begin(), specs.end(), [](const AccuracySceneSpec& sp) { return sp.inside; }))
        md << insideSection(run, configs, specs, finerGrid);

    md << "## Notes\n\n"
       << "- Reading the errors: the per-channel relative RMS is dominated by the brightest pixels "
          "(forward-scattered light next to the star in the inside views), where the "
          "reference's own noise is largest too (the 1/r² of a point source); the display "
          "error weighs the whole frame as a viewer sees it. An error close to the noise "
          "column is not resolved: subtract in quadrature for an estimate of the model error "
          "alone.\n"
       << "- Times are the CPU renderer's; the GPU path computes the same images "
          "(docs/rendering.md) and its time per frame is in docs/performance.md. The ratios "
          "between presets are what carries over.\n"
       << "- The star clearance of the automatic levels was calibrated on these scenes only "
          "(camera 0.22 pc from the star: 1.8 level-1 edges kept the level's benefit, 0.9 "
          "level-2 edges did not); other geometries may want another value.\n"
       << "- Sizes: " << sizes.gridResolution << "³ grids and " << sizes.imageSize
       << "² images keep the full report to a few "
          "minutes on 2 shared cores; errors of the step and table terms scale with the voxel "
          "size, not the grid's count, so they carry over to larger grids of the same nebula, "
          "while the multires terms depend on the pyramid's depth.\n"
       << "- Report wall time: "
       << fmt("%.0f s",
              std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count())
       << ".\n";

    ReportResult result;
    result.markdown = md.str();
    const std::filesystem::path svgPath =
        options.svg.empty() ? options.markdown.parent_path() / "accuracy-plot.svg" : options.svg;
    if (!options.markdown.parent_path().empty())
        std::filesystem::create_directories(options.markdown.parent_path());
    writeFileAtomically(svgPath, svgPlot(points, sweep));
    writeFileAtomically(options.markdown, result.markdown);
    if (!options.writeBaseline.empty()) {
        writeBaseline(options.writeBaseline, run);
        log("wrote the baseline " + options.writeBaseline.string());
    }
    if (gate) {
        result.checked = true;
        result.passed = gate->passed();
        result.gateSummary = gate->summary();
        for (const auto& [name, g] : faults)
            if (g.passed()) {
                result.passed = false;
                result.gateSummary +=
                    "  the gate cannot fail: the fault \"" + name + "\" passes it\n";
            }
    }
    return result;
}

}  // namespace dustdome::accuracy
