#include "commands.h"

#include "dustdome/accuracy/report.h"
#include "dustdome/accuracy/slab.h"

#include <cstdio>
#include <iostream>

namespace dustdome::tools {

void addAccuracyCommands(CLI::App& app, CLI::App& bench, CommandContext& ctx) {
    CLI::App* accuracy =
        app.add_subcommand("accuracy", "The fast renderer measured against the exact reference");
    accuracy->require_subcommand(1);
    CLI::App* report = accuracy->add_subcommand("report",
                                                "Measure every preset on every scene and write "
                                                "docs/accuracy.md and docs/accuracy-plot.svg");
    auto options = std::make_shared<accuracy::ReportOptions>();
    report->add_option("--out", options->markdown, "The markdown file (the SVG goes beside it)");
    report->add_flag("--quick", options->quick,
                     "The CI gate's sizes: the full scenes against a reference of 64 instead of "
                     "256 paths per pixel");
    report->add_option("--check", options->checkBaseline,
                       "Compare with this baseline (accuracy/baseline/quick.json or full.json) and "
                       "exit 1 when an error "
                       "grows beyond the reference's noise (docs/accuracy.md \"The gate\")");
    report->add_option("--write-baseline", options->writeBaseline,
                       "Write this run's errors as the new baseline");
    report->add_option(
        "--seed", options->seed,
        "The reference's seed (a baseline's errors move within the gate's bound with it)");
    report->callback([options, &ctx] {
        options->log = [](const std::string& line) { std::cerr << line << "\n"; };
        const accuracy::ReportResult r = accuracy::writeAccuracyReport(*options);
        std::cout << "wrote " << options->markdown.string() << "\n";
        if (r.checked) std::cout << r.gateSummary;
        if (!r.passed) ctx.exitCode = k_exitError;
    });

    CLI::App* slab = bench.add_subcommand(
        "accuracy-slab", "The reference's slab benchmark (van de Hulst, g = 0.75, tau = 1)");
    auto photons = std::make_shared<std::uint64_t>(1u << 22);
    slab->add_option("--photons", *photons, "Photons");
    slab->callback([photons] {
        const optics::HenyeyGreenstein phase(0.75);
        const accuracy::SlabResult r =
            accuracy::simulateSlab({.opticalDepth = 1.0, .albedo = 1.0, .phase = &phase}, *photons);
        std::printf(
            "R = %.6f +- %.6f (ref 0.078742), T = %.6f +- %.6f (ref 0.553379), %.2f s, %.2f "
            "Mphotons/s\n",
            r.reflected, r.reflectedError, r.transmittedDiffuse, r.transmittedDiffuseError,
            r.seconds, double(r.photons) / r.seconds * 1e-6);
    });
}

}  // namespace dustdome::tools
