#pragma once
// The accuracy report as a gate (issue 17 item 6): a run's errors against a committed baseline
// (accuracy/baseline/quick.json for CI, accuracy/baseline/full.json for docs/accuracy.md). A row
// fails when its error grows by more than the reference's own noise allows:
//
//     E_now − E_baseline > k · sqrt(sd_now² + sd_baseline²)
//
// with sd the standard deviation of each measured error that the reference's Monte-Carlo noise
// causes (ImageError::channelSd, displaySd: the delta method, docs/accuracy.md "The gate"), and
// k the one-sided normal quantile that keeps the chance of any false alarm in the whole run below
// GateOptions::falseAlarmRate when the reference is redrawn with another seed (Bonferroni over
// every compared row and metric). With the baseline's own seed the reference is the same image,
// bit for bit, and an unchanged fast renderer reproduces every error exactly.
#include "dustdome/accuracy/report.h"

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace dustdome::accuracy {

struct GateOptions {
    // The chance that a run with an unchanged fast renderer but another reference seed fails
    // anywhere (family-wise, Bonferroni).
    double falseAlarmRate = 0.01;
};

enum class GateVerdict { Within, Regression, Improvement };

struct GateRow {
    std::string scene, config, metric;  // metric: "R", "V", "B" or "display"
    double baseline = 0.0, now = 0.0;
    double baselineSd = 0.0, nowSd = 0.0;
    double bound = 0.0;  // k · sqrt(sd_now² + sd_baseline²)
    GateVerdict verdict = GateVerdict::Within;
    // (now − baseline) / sqrt(sd_now² + sd_baseline²): the change in standard deviations.
    double z() const;
};

struct GateResult {
    std::filesystem::path baselinePath;
    std::string baselineDate;
    std::uint64_t baselineSeed = 0;
    double k = 0.0;  // the threshold in standard deviations
    std::vector<GateRow> rows;
    // Rows of one run that the other lacks (a configuration or scene added or dropped): each is
    // a failure, since the gate must compare every scene and configuration.
    std::vector<std::string> unmatched;
    int regressions() const;
    int improvements() const;
    bool passed() const { return regressions() == 0 && unmatched.empty(); }
    std::string summary() const;  // a few lines for the terminal: the verdict and the worst rows
};

// The one-sided standard normal quantile z with P(Z > z) = p (bisection on erfc).
double normalQuantileAbove(double p);

// Throws dustdome::Error when a run at `run` sizes cannot be compared with a baseline made at
// `baseline` sizes (their errors differ by construction).
void requireComparableSizes(const AccuracySizes& run, const AccuracySizes& baseline);

// Throws as requireComparableSizes.
GateResult checkAgainstBaseline(const AccuracyMeasurements& now,
                                const AccuracyMeasurements& baseline,
                                const GateOptions& options = {});

// Deliberate errors of the fast renderer that the gate must catch: each run of the report applies
// them to its own fast images (the references unchanged) and checks the result against the
// unperturbed run (docs/accuracy.md "What the gate catches"); a check with --check fails when one
// of them passes, since the gate could then not have failed on it. severity scales them (the unit
// tests use larger faults at smaller sizes): the star's luminosity × (1 + 0.05 severity), the step
// × 2^severity, the albedo × (1 − 0.1 severity), and one multires level more.
struct RendererFault {
    std::string name;
    std::function<void(render::RenderScene&, render::MarchSettings&)> apply;
};
std::vector<RendererFault> gateFaults(double severity = 1.0);

// The baseline file: JSON holding the sizes, the seed and every row's errors and their sds.
std::string baselineJson(const AccuracyMeasurements& run);
AccuracyMeasurements parseBaseline(const std::string& json, const std::string& name);
AccuracyMeasurements readBaseline(const std::filesystem::path& path);
void writeBaseline(const std::filesystem::path& path, const AccuracyMeasurements& run);

}  // namespace dustdome::accuracy
