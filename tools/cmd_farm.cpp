#include "commands.h"

namespace dustdome::tools {

void addFarmCommands(CLI::App&, CLI::App&, CommandContext&) {}

}  // namespace dustdome::tools
