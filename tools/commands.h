#pragma once
// The dustdome command: one binary, one file per area (cmd_<area>.cpp). Each add*Commands
// registers its subcommands on `app` and its benchmarks under `dustdome bench` (the `bench` app),
// with callbacks that call library code. Callbacks report failure by throwing dustdome::Error
// (printed, exit 1) or by setting ctx.exitCode; only main() exits the process (STYLE.md: tools
// are thin).
#include <CLI/CLI.hpp>

namespace dustdome::tools {

struct CommandContext {
    int exitCode = 0;
};

void addInfoCommands(CLI::App& app, CLI::App& bench, CommandContext& ctx);
void addRenderCommands(CLI::App& app, CLI::App& bench, CommandContext& ctx);
void addVolumeCommands(CLI::App& app, CLI::App& bench, CommandContext& ctx);
void addFisheyeCommands(CLI::App& app, CLI::App& bench, CommandContext& ctx);
void addOpticsCommands(CLI::App& app, CLI::App& bench, CommandContext& ctx);
void addTimelineCommands(CLI::App& app, CLI::App& bench, CommandContext& ctx);
void addSequenceCommands(CLI::App& app, CLI::App& bench, CommandContext& ctx);
void addAccuracyCommands(CLI::App& app, CLI::App& bench, CommandContext& ctx);
void addFarmCommands(CLI::App& app, CLI::App& bench, CommandContext& ctx);
void addPreviewCommands(CLI::App& app, CLI::App& bench, CommandContext& ctx);
void addReconstructCommands(CLI::App& app, CLI::App& bench, CommandContext& ctx);

}  // namespace dustdome::tools
