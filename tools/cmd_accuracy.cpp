#include "commands.h"

namespace dustdome::tools {

void addAccuracyCommands(CLI::App&, CLI::App&, CommandContext&) {}

}  // namespace dustdome::tools
