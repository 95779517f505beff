#include "commands.h"

#include "dustdome/base/version.h"

#include <cstdio>

namespace dustdome::tools {
void addInfoCommands(CLI::App& app, CLI::App&, CommandContext&) {
    auto* cmd = app.add_subcommand("info", "Print the software and GL environment for bug reports");
    cmd->callback([] { std::printf("dustdome %s\n", std::string(versionString()).c_str()); });
}
}  // namespace dustdome::tools
