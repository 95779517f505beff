#include "dustdome/accuracy/gate.h"

#include "dustdome/base/atomic_file.h"
#include "dustdome/base/error.h"
#include "dustdome/base/format.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>

namespace dustdome::accuracy {

namespace {

constexpr const char* k_format = "dustdome accuracy baseline 1";
const char* const k_metrics[4] = {"R", "V", "B", "display"};

double metricValue(const ImageError& e, int m) {
    return m < 3 ? e.channel[m] : e.display;
}
double metricSd(const ImageError& e, int m) {
    return m < 3 ? e.channelSd[m] : e.displaySd;
}

std::string percent(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.2f%%", 100.0 * v);
    return buf;
}

}  // namespace

double GateRow::z() const {
    const double s = std::hypot(nowSd, baselineSd);
    return s > 0 ? (now - baseline) / s
                 : (now == baseline ? 0.0 : std::copysign(INFINITY, now - baseline));
}

int GateResult::regressions() const {
    return int(std::count_if(rows.begin(), rows.end(), [](const GateRow& r) {
        return r.verdict == GateVerdict::Regression;
    }));
}
int GateResult::improvements() const {
    return int(std::count_if(rows.begin(), rows.end(), [](const GateRow& r) {
        return r.verdict == GateVerdict::Improvement;
    }));
}

std::string GateResult::summary() const {
    std::ostringstream s;
    s << "accuracy gate against " << baselinePath.string() << " (" << baselineDate << ", seed "
      << baselineSeed << "): " << rows.size() << " errors compared, threshold " << shortNumber(k)
      << " standard deviations: " << (passed() ? "passed" : "FAILED") << "; " << regressions()
      << " regressions, " << improvements() << " improvements";
    if (!unmatched.empty()) s << ", " << unmatched.size() << " rows unmatched";
    s << "\n";
    for (const std::string& u : unmatched) s << "  unmatched: " << u << "\n";
    auto line = [&](const GateRow& r, const char* tag) {
        s << "  " << tag << ": " << r.scene << ", " << r.config << ", " << r.metric << ": "
          << percent(r.baseline) << " -> " << percent(r.now) << " (bound +" << percent(r.bound)
          << ", z = " << shortNumber(r.z()) << ")\n";
    };
    for (const GateRow& r : rows)
        if (r.verdict == GateVerdict::Regression) line(r, "regression");
    for (const GateRow& r : rows)
        if (r.verdict == GateVerdict::Improvement)
            line(r, "improvement (regenerate the baseline to keep it)");
    if (!rows.empty()) {
        const auto worst =
            std::max_element(rows.begin(), rows.end(),
                             [](const GateRow& a, const GateRow& b) { return a.z() < b.z(); });
        line(*worst, "largest growth");
    }
    return s.str();
}

double normalQuantileAbove(double p) {
    if (!(p > 0.0 && p < 1.0))
        throw Error("normalQuantileAbove: p must be in (0, 1) (got " + shortNumber(p) + ")");
    // P(Z > z) = erfc(z/√2)/2 falls monotonically in z.
    double lo = -40.0, hi = 40.0;
    for (int i = 0; i < 200; ++i) {
        const double mid = 0.5 * (lo + hi);
        (0.5 * std::erfc(mid / std::sqrt(2.0)) > p ? lo : hi) = mid;
    }
    return 0.5 * (lo + hi);
}

void requireComparableSizes(const AccuracySizes& run, const AccuracySizes& baseline) {
    // The reference's paths may differ: they set its noise, which each row's sd holds, and the
    // bound's variance sum is an upper bound when the runs share paths (the same seed's first
    // pass: positively correlated errors differ less than independent ones).
    if (!run.sameFastImages(baseline))
        throw Error("accuracy gate: the baseline was measured at " + baseline.describe() +
                    ", this run at " + run.describe() +
                    "; compare a run with a baseline of the same grid, image and table sizes");
}

GateResult checkAgainstBaseline(const AccuracyMeasurements& now,
                                const AccuracyMeasurements& baseline, const GateOptions& options) {
    requireComparableSizes(now.sizes, baseline.sizes);
    GateResult g;
    g.baselineDate = baseline.date;
    g.baselineSeed = baseline.seed;
    std::map<std::pair<std::string, std::string>, const AccuracyMeasurement*> base;
    for (std::size_t si = 0; si < baseline.scenes.size(); ++si)
        for (std::size_t ci = 0; ci < baseline.configs.size(); ++ci)
            base[{baseline.scenes[si], baseline.configs[ci]}] = &baseline.results[si][ci];
    std::map<std::pair<std::string, std::string>, bool> seen;
    for (std::size_t si = 0; si < now.scenes.size(); ++si)
        for (std::size_t ci = 0; ci < now.configs.size(); ++ci) {
            const auto key = std::pair{now.scenes[si], now.configs[ci]};
            const auto it = base.find(key);
            if (it == base.end()) {
                g.unmatched.push_back(key.first + ", " + key.second + ": not in the baseline");
                continue;
            }
            seen[key] = true;
            for (int m = 0; m < 4; ++m) {
                GateRow r;
                r.scene = key.first;
                r.config = key.second;
                r.metric = k_metrics[m];
                r.baseline = metricValue(it->second->error, m);
                r.baselineSd = metricSd(it->second->error, m);
                r.now = metricValue(now.results[si][ci].error, m);
                r.nowSd = metricSd(now.results[si][ci].error, m);
                g.rows.push_back(r);
            }
        }
    for (const auto& [key, m] : base)
        if (!seen.count(key))
            g.unmatched.push_back(key.first + ", " + key.second +
                                  ": in the baseline, not in this run");
    // Bonferroni: each of the n one-sided tests at falseAlarmRate / n.
    g.k = normalQuantileAbove(options.falseAlarmRate /
                              double(std::max<std::size_t>(1, g.rows.size())));
    for (GateRow& r : g.rows) {
        r.bound = g.k * std::hypot(r.nowSd, r.baselineSd);
        if (r.now - r.baseline > r.bound)
            r.verdict = GateVerdict::Regression;
        else if (r.baseline - r.now > r.bound)
            r.verdict = GateVerdict::Improvement;
    }
    return g;
}

std::vector<RendererFault> gateFaults(double severity) {
    const double gain = 1.0 + 0.05 * severity, step = std::exp2(severity),
                 albedo = 1.0 - 0.1 * severity;
    return {
        {"star luminosity × " + shortNumber(gain) + " (a flux or table normalization off by " +
             shortNumber(100 * (gain - 1)) + "%)",
         [gain](render::RenderScene& s, render::MarchSettings&) {
             for (render::RenderStar& star : s.stars)
                 star.luminosity = {gain * star.luminosity.r, gain * star.luminosity.g,
                                    gain * star.luminosity.b};
         }},
        {"step × " + shortNumber(step),
         [step](render::RenderScene&, render::MarchSettings& m) { m.stepVoxels *= step; }},
        {"albedo × " + shortNumber(albedo) + " in the march (its extinction τ_sct/a off by " +
             shortNumber(std::round(100 * (1 / albedo - 1))) + "%)",
         [albedo](render::RenderScene& s, render::MarchSettings&) { s.optics.albedo *= albedo; }},
        {"one multires level more (at most 3)",
         [](render::RenderScene&, render::MarchSettings& m) {
             m.multiresLevels = std::min(3, m.multiresLevels + 1);
         }},
    };
}

std::string baselineJson(const AccuracyMeasurements& run) {
    using nlohmann::json;
    json j;
    j["format"] = k_format;
    j["regenerate"] =
        "dustdome accuracy report [--quick] --write-baseline FILE (docs/accuracy.md \"The gate\")";
    j["date"] = run.date;
    j["seed"] = run.seed;
    j["sizes"] = {{"grid_resolution", run.sizes.gridResolution},
                  {"image_size", run.sizes.imageSize},
                  {"samples_per_pixel", run.sizes.samplesPerPixel},
                  {"reference_noise_target", run.sizes.referenceNoiseTarget},
                  {"reference_max_samples", run.sizes.referenceMaxSamples},
                  {"table_photons", run.sizes.tablePhotons},
                  {"table_tau_rows", run.sizes.tableTauRows}};
    json rows = json::array();
    for (std::size_t si = 0; si < run.scenes.size(); ++si)
        for (std::size_t ci = 0; ci < run.configs.size(); ++ci) {
            const AccuracyMeasurement& m = run.results[si][ci];
            const ImageError& e = m.error;
            rows.push_back({{"scene", run.scenes[si]},
                            {"config", run.configs[ci]},
                            {"levels", m.levels},
                            {"error", {e.channel[0], e.channel[1], e.channel[2]}},
                            {"sd", {e.channelSd[0], e.channelSd[1], e.channelSd[2]}},
                            {"noise", {e.noise[0], e.noise[1], e.noise[2]}},
                            {"display", e.display},
                            {"display_sd", e.displaySd}});
        }
    j["rows"] = rows;
    return j.dump(1) + "\n";
}

AccuracyMeasurements parseBaseline(const std::string& text, const std::string& name) {
    using nlohmann::json;
    AccuracyMeasurements run;
    try {
        const json j = json::parse(text);
        if (j.at("format").get<std::string>() != k_format)
            throw Error(name + ": not a baseline of format \"" + std::string(k_format) + "\"");
        run.date = j.at("date").get<std::string>();
        run.seed = j.at("seed").get<std::uint64_t>();
        const json& s = j.at("sizes");
        run.sizes.gridResolution = s.at("grid_resolution").get<int>();
        run.sizes.imageSize = s.at("image_size").get<int>();
        run.sizes.samplesPerPixel = s.at("samples_per_pixel").get<int>();
        run.sizes.tablePhotons = s.at("table_photons").get<int>();
        run.sizes.tableTauRows = s.at("table_tau_rows").get<int>();
        // Baselines from before per-scene reference paths had samplesPerPixel only.
        run.sizes.referenceNoiseTarget = s.value("reference_noise_target", 0.0);
        run.sizes.referenceMaxSamples = s.value("reference_max_samples", run.sizes.samplesPerPixel);
        std::map<std::string, std::size_t> sceneIndex, configIndex;
        for (const json& r : j.at("rows")) {
            const std::string scene = r.at("scene").get<std::string>(),
                              config = r.at("config").get<std::string>();
            if (!sceneIndex.count(scene)) {
                sceneIndex[scene] = run.scenes.size();
                run.scenes.push_back(scene);
            }
            if (!configIndex.count(config)) {
                configIndex[config] = run.configs.size();
                run.configs.push_back(config);
            }
        }
        run.results.assign(run.scenes.size(), std::vector<AccuracyMeasurement>(run.configs.size()));
        std::vector<std::vector<bool>> filled(run.scenes.size(),
                                              std::vector<bool>(run.configs.size(), false));
        for (const json& r : j.at("rows")) {
            const std::size_t si = sceneIndex.at(r.at("scene").get<std::string>());
            const std::size_t ci = configIndex.at(r.at("config").get<std::string>());
            if (filled[si][ci])
                throw Error(name + ": row " + run.scenes[si] + ", " + run.configs[ci] +
                            " appears twice");
            filled[si][ci] = true;
            AccuracyMeasurement& m = run.results[si][ci];
            m.levels = r.at("levels").get<int>();
            for (std::size_t c = 0; c < 3; ++c) {
                m.error.channel[c] = r.at("error").at(c).get<double>();
                m.error.channelSd[c] = r.at("sd").at(c).get<double>();
                m.error.noise[c] = r.at("noise").at(c).get<double>();
            }
            m.error.display = r.at("display").get<double>();
            m.error.displaySd = r.at("display_sd").get<double>();
        }
        for (std::size_t si = 0; si < run.scenes.size(); ++si)
            for (std::size_t ci = 0; ci < run.configs.size(); ++ci)
                if (!filled[si][ci])
                    throw Error(name + ": row " + run.scenes[si] + ", " + run.configs[ci] +
                                " is missing");
    } catch (const json::exception& e) {
        throw Error(name + ": " + e.what());
    }
    return run;
}

AccuracyMeasurements readBaseline(const std::filesystem::path& path) {
    return parseBaseline(readFile(path), path.string());
}

void writeBaseline(const std::filesystem::path& path, const AccuracyMeasurements& run) {
    writeFileAtomically(path, baselineJson(run));
}

}  // namespace dustdome::accuracy
