#include "commands.h"

namespace dustdome::tools {

void addReconstructCommands(CLI::App&, CLI::App&, CommandContext&) {}

}  // namespace dustdome::tools
