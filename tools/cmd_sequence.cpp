#include "commands.h"

namespace dustdome::tools {

void addSequenceCommands(CLI::App&, CLI::App&, CommandContext&) {}

}  // namespace dustdome::tools
