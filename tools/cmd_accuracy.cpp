#include "commands.h"

#include "dustdome/accuracy/report.h"
#include "dustdome/accuracy/slab.h"

#include <cstdio>
#include <iostream>

namespace dustdome::tools {

void addAccuracyCommands(CLI::App& app, CLI::App& bench, CommandContext&) {
    CLI::App* accuracy = app.add_subcommand("accuracy", "The fast renderer measured against the exact reference");
    accuracy->require_subcommand(1);
    CLI::App* report = accuracy->add_subcommand(
        "report", "Measure every preset on every scene and write docs/accuracy.md and docs/accuracy-plot.svg");
    auto options = std::make_shared<accuracy::ReportOptions>();
    report->add_option("--out", options->markdown, "The markdown file (the SVG goes beside it)");
    report->add_flag("--quick", options->quick, "Small sizes and counts (a smoke run, noisy numbers)");
    report->callback([options] {
        options->log = [](const std::string& line) { std::cerr << line << "\n"; };
        accuracy::writeAccuracyReport(*options);
        std::cout << "wrote " << options->markdown.string() << "\n";
    });

    CLI::App* slab = bench.add_subcommand("accuracy-slab", "The reference's slab benchmark (van de Hulst, g = 0.75, tau = 1)");
    auto photons = std::make_shared<std::uint64_t>(1u << 22);
    slab->add_option("--photons", *photons, "Photons");
    slab->callback([photons] {
        const optics::HenyeyGreenstein phase(0.75);
        const accuracy::SlabResult r = accuracy::simulateSlab({.opticalDepth = 1.0, .albedo = 1.0, .phase = &phase}, *photons);
        std::printf("R = %.6f +- %.6f (ref 0.078742), T = %.6f +- %.6f (ref 0.553379), %.2f s, %.2f Mphotons/s\n",
                    r.reflected, r.reflectedError, r.transmittedDiffuse, r.transmittedDiffuseError, r.seconds,
                    double(r.photons) / r.seconds * 1e-6);
    });
}

}  // namespace dustdome::tools
