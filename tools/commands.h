#pragma once
// The dustdome command: one binary, one subcommand per file (cmd_<name>.cpp). Each add*Command
// registers its options and a callback that calls library code. Callbacks report failure by
// throwing dustdome::Error (printed as "dustdome: error: ...", exit 1) or by setting
// ctx.exitCode; only main() exits the process (STYLE.md: tools are thin).
#include <CLI/CLI.hpp>

namespace dustdome::tools {

struct CommandContext {
    int exitCode = 0;
};

void addInfoCommand(CLI::App& app, CommandContext& ctx);

}  // namespace dustdome::tools
