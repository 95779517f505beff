#pragma once
// The dustdome command: one binary, one file per area (cmd_<area>.cpp). Each add*Commands
// registers its subcommands on `app` and its benchmarks under `dustdome bench` (the `bench` app),
// with callbacks that call library code. Callbacks report failure by throwing dustdome::Error
// (printed, exit 1) or by setting ctx.exitCode; only main() exits the process (STYLE.md: tools
// are thin).
#include "dustdome/sequence/frames.h"

#include <CLI/CLI.hpp>

namespace dustdome::tools {

// The exit statuses of every command (README "Exit status").
inline constexpr int k_exitOk = 0;
inline constexpr int k_exitError = 1;       // bad input (a file, a value) or a failed render
inline constexpr int k_exitUsage = 2;       // a command line that does not parse
inline constexpr int k_exitIncomplete = 3;  // farm status: frames missing or invalid
inline constexpr int k_exitInternal = 70;   // a bug in dustdome (sysexits.h EX_SOFTWARE)
inline constexpr int k_exitInterrupted = sequence::k_exitInterrupted;  // 130: SIGINT or SIGTERM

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
void addSkyCommands(CLI::App& app, CLI::App& bench, CommandContext& ctx);

}  // namespace dustdome::tools
