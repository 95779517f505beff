#include "commands.h"

namespace dustdome::tools {

void addPreviewCommands(CLI::App&, CLI::App&, CommandContext&) {}

}  // namespace dustdome::tools
