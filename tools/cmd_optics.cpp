// dustdome table / optics / bench optics: thin wrappers over core/optics.
#include "commands.h"

#include "dustdome/base/atomic_file.h"
#include "dustdome/base/error.h"
#include "dustdome/base/progress.h"
#include "dustdome/optics/extinction.h"
#include "dustdome/optics/scattering_table.h"
#include "dustdome/optics/spectral_types.h"
#include "dustdome/optics/star_color.h"
#include "dustdome/optics/table_cache.h"
#include "dustdome/optics/table_io.h"

#include <tbb/global_control.h>
#include <tbb/info.h>

#include <algorithm>
#include <cstdio>
#include <ctime>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

namespace dustdome::tools {

namespace {

struct TableOptions {
    double albedo = 0.6;
    double g = 0.6;
    std::string phaseFile;
    std::uint64_t photons = optics::ScatteringTableParams{}.photons;
    std::uint64_t seed = 1;
    int tauCount = 1000;
    double tauMin = 0.0, tauMax = 10.0;
    int muBins = 72;
    int threads = 0;
    std::string cacheDir;
    bool noCache = false;
    bool quiet = false;
    std::string out, plot;
};

// Shared by `table` and `bench optics`.
void addGridOptions(CLI::App* cmd, TableOptions& o) {
    cmd->add_option("--photons", o.photons, "Photons per tau row")->capture_default_str();
    cmd->add_option("--seed", o.seed, "Random seed")->capture_default_str();
    cmd->add_option("--tau-count", o.tauCount, "Number of tau rows")->capture_default_str();
    cmd->add_option("--tau-min", o.tauMin, "First tau row")->capture_default_str();
    cmd->add_option("--tau-max", o.tauMax, "Last tau row")->capture_default_str();
    cmd->add_option("--mu-bins", o.muBins, "Number of mu bins from -1 to 1 (raised for a forward peak narrower than 4 degrees, as the renderer's tables: docs/optics.md)")->capture_default_str();
    cmd->add_option("--threads", o.threads, "Worker threads (0: all cores)")->capture_default_str();
}

optics::ScatteringTableParams paramsFrom(const TableOptions& o) {
    optics::ScatteringTableParams p;
    p.albedo = o.albedo;
    p.phase = optics::makePhaseFunction(o.g, o.phaseFile);
    // The renderer's grid for this phase function (AnimatedScatteringTables::tableAt).
    p.grid = optics::forwardPeakGrid({o.tauCount, o.tauMin, o.tauMax, o.muBins}, *p.phase);
    p.photons = o.photons;
    p.seed = o.seed;
    p.validate();
    return p;
}

std::unique_ptr<tbb::global_control> threadLimit(int threads) {
    if (threads < 0) throw Error("--threads " + std::to_string(threads) + " must be 0 or more");
    if (threads == 0) return nullptr;
    return std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                                 std::size_t(threads));
}

void runTable(const TableOptions& o) {
    if (o.out.empty() && o.plot.empty())
        throw Error("table: give --out FILE.exr and/or --plot FILE.svg");
    const auto limit = threadLimit(o.threads);
    const optics::ScatteringTableParams params = paramsFrom(o);
    const std::filesystem::path cacheDir =
        o.cacheDir.empty() ? optics::defaultCacheDirectory() : std::filesystem::path(o.cacheDir);
    optics::ScatteringTableCache cache(cacheDir);
    // No progress bar for a table that will come from the cache.
    std::error_code ec;
    const bool cached = !o.noCache && std::filesystem::exists(cache.entryPath(params), ec);
    Progress progress("scattering table", std::uint64_t(params.grid.tauCount), o.quiet || cached);
    std::shared_ptr<const optics::ScatteringTable> table;
    std::string how;
    if (o.noCache) {
        optics::ScatteringTableStats stats;
        table = std::make_shared<const optics::ScatteringTable>(
            optics::computeScatteringTable(params, &stats, &progress));
        char buf[128];
        std::snprintf(buf, sizeof buf, "computed in %.2f s (%.1f M interactions/s)", stats.seconds,
                      double(stats.interactions) / stats.seconds * 1e-6);
        how = buf;
    } else {
        optics::CacheOutcome outcome{};
        std::string why;
        table = cache.get(params, &outcome, &progress, &why);
        how = std::string(optics::cacheOutcomeName(outcome)) + " (" +
              cache.entryPath(params).string() + ")";
        if (outcome == optics::CacheOutcome::Recomputed) how += ", stale entry: " + why;
    }
    progress.finish();
    if (!o.out.empty()) optics::writeScatteringTableExr(o.out, *table, params);
    if (!o.plot.empty())
        writeFileAtomically(o.plot, optics::scatteringPlotSvg(
                                        *table, params, optics::defaultPlotTaus(params.grid)));
    if (!o.quiet) {
        std::printf("table: a=%g, %s, %d x %d, %llu photons/row: %s\n", params.albedo,
                    params.phase->describe().c_str(), params.grid.tauCount, params.grid.muBins,
                    static_cast<unsigned long long>(params.photons), how.c_str());
        if (!o.out.empty()) std::printf("wrote %s\n", o.out.c_str());
        if (!o.plot.empty()) std::printf("wrote %s\n", o.plot.c_str());
    }
}

struct OpticsOptions {
    double rv = 3.1;
    std::string law = "ccm89";
    std::optional<double> temperature;
    std::string type;
    double luminosity = 1.0;
};

void runOptics(const OpticsOptions& o) {
    const optics::ExtinctionLaw law = optics::parseExtinctionLaw(o.law);
    const optics::Rgb k = optics::channelExtinctionRatios(o.rv, law);
    optics::StarColorSpec spec;
    spec.temperatureK = o.temperature;
    if (!o.type.empty()) spec.spectralType = o.type;
    if (!spec.temperatureK && !spec.spectralType) spec.temperatureK = optics::k_whiteTemperatureK;
    spec.luminosity = o.luminosity;
    const optics::Rgb c = optics::starChannelLuminosity(spec);
    const double t = *optics::specTemperature(spec);
    std::printf("{\n  \"rv\": %.6g,\n  \"law\": \"%s\",\n  \"extinction_ratios\": {", o.rv,
                std::string(optics::extinctionLawName(law)).c_str());
    bool first = true;
    for (const optics::JohnsonBand& b : optics::k_johnsonBands) {
        std::printf("%s\n    \"%s\": {\"wavelength_um\": %.4g, \"a_over_av\": %.6f}",
                    first ? "" : ",", std::string(b.name).c_str(), b.effectiveWavelengthUm,
                    optics::channel(k, b.band));
        first = false;
    }
    std::printf("\n  },\n  \"star\": {\n");
    if (spec.spectralType) std::printf("    \"type\": \"%s\",\n", spec.spectralType->c_str());
    std::printf("    \"temperature_k\": %.6g,\n    \"luminosity\": %.6g,\n", t, o.luminosity);
    std::printf("    \"color_rgb\": [%.6f, %.6f, %.6f]\n  }\n}\n", c.r, c.g, c.b);
}

struct BenchOptions {
    TableOptions table;
    int repeat = 5;
};

void runBench(const BenchOptions& o) {
    if (o.repeat < 1) throw Error("--repeat must be at least 1");
    const auto limit = threadLimit(o.table.threads);
    const optics::ScatteringTableParams params = paramsFrom(o.table);
    const int threads = o.table.threads > 0 ? o.table.threads : tbb::info::default_concurrency();
    std::printf("bench optics: a=%g, %s, %d x %d, %llu photons/row, %d threads, %d runs\n",
                params.albedo, params.phase->describe().c_str(), params.grid.tauCount,
                params.grid.muBins, static_cast<unsigned long long>(params.photons), threads,
                o.repeat);
    std::vector<double> seconds, rates, cpuRates;
    for (int i = 0; i < o.repeat; ++i) {
        optics::ScatteringTableStats s;
        // Process CPU time as well as wall time: on a shared machine the wall-clock rate falls
        // with the load, the rate per CPU-second much less.
        const std::clock_t c0 = std::clock();
        optics::computeScatteringTable(params, &s);
        const double cpu = double(std::clock() - c0) / CLOCKS_PER_SEC;
        seconds.push_back(s.seconds);
        rates.push_back(double(s.interactions) / s.seconds);
        cpuRates.push_back(double(s.interactions) / cpu);
        std::printf(
            "  run %d: %.3f s, %.1f M interactions (%.2f per photon), %.1f M/s; "
            "%.2f CPU s, %.1f M per CPU-second\n",
            i + 1, s.seconds, double(s.interactions) * 1e-6,
            double(s.interactions) / double(s.photons), rates.back() * 1e-6, cpu,
            cpuRates.back() * 1e-6);
        std::fflush(stdout);
    }
    auto median = [](std::vector<double> v) {
        std::sort(v.begin(), v.end());
        const std::size_t n = v.size();
        return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
    };
    const double t = median(seconds), r = median(rates), rc = median(cpuRates);
    std::printf(
        "median: %.3f s per table (target <= 10 s: %s), %.1f M interactions/s (target >= "
        "50: %s)\n",
        t, t <= 10.0 ? "met" : "NOT met", r * 1e-6, r >= 50e6 ? "met" : "NOT met");
    std::printf(
        "median per CPU-second: %.1f M interactions (x %d threads: ~%.1f M/s if the cores "
        "were not shared)\n",
        rc * 1e-6, threads, rc * threads * 1e-6);
}

}  // namespace

void addOpticsCommands(CLI::App& app, CLI::App& bench, CommandContext&) {
    auto table = std::make_shared<TableOptions>();
    auto* t = app.add_subcommand(
        "table",
        "Compute (or load from the cache) a Monte-Carlo voxel scattering table S(tau, mu)");
    t->add_option("--albedo", table->albedo, "Dust albedo a in [0, 1]")->capture_default_str();
    auto* g = t->add_option("--g", table->g, "Henyey-Greenstein anisotropy g in (-1, 1)")
                  ->capture_default_str();
    t->add_option("--phase", table->phaseFile,
                  "Tabulated phase function file (two columns: mu p), instead of --g")
        ->excludes(g);
    addGridOptions(t, *table);
    t->add_option("--cache-dir", table->cacheDir,
                  "Table cache directory (default $DUSTDOME_CACHE_DIR, $XDG_CACHE_HOME/dustdome, "
                  "~/.cache/dustdome)");
    t->add_flag("--no-cache", table->noCache, "Compute without reading or writing the cache");
    t->add_flag("--quiet", table->quiet, "No progress or summary");
    t->add_option("--out", table->out, "Write S as a one-channel float EXR");
    t->add_option("--plot", table->plot, "Write an SVG polar plot like paper 000 Fig. 4");
    t->callback([table] { runTable(*table); });

    auto opt = std::make_shared<OpticsOptions>();
    auto* o = app.add_subcommand(
        "optics", "Print per-channel extinction ratios and a star's channel color as JSON");
    o->add_option("--rv", opt->rv, "Ratio of total to selective extinction R_V")
        ->capture_default_str();
    o->add_option("--law", opt->law, "Extinction law: ccm89 or od94")->capture_default_str();
    auto* temp = o->add_option("--temperature", opt->temperature, "Star temperature in K");
    o->add_option("--type", opt->type, "Spectral type, e.g. G2V, B5V")->excludes(temp);
    o->add_option("--luminosity", opt->luminosity, "V-band luminosity scale")
        ->capture_default_str();
    o->callback([opt] { runOptics(*opt); });

    auto bo = std::make_shared<BenchOptions>();
    auto* b = bench.add_subcommand(
        "optics", "Time the default scattering table (a = g = 0.6, 1000 x 72), no cache");
    b->add_option("--albedo", bo->table.albedo, "Dust albedo")->capture_default_str();
    b->add_option("--g", bo->table.g, "Henyey-Greenstein g")->capture_default_str();
    addGridOptions(b, bo->table);
    b->add_option("--repeat", bo->repeat, "Runs; the median is reported")->capture_default_str();
    b->callback([bo] { runBench(*bo); });
}

}  // namespace dustdome::tools
