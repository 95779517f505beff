#include "commands.h"

#include "dustdome/base/error.h"
#include "dustdome/base/version.h"

#include <cstdio>
#include <exception>
#include <string>

int main(int argc, char** argv) {
    using namespace dustdome::tools;
    CLI::App app{"dustdome: physically based nebulae for planetarium domes"};
    app.set_version_flag("--version", std::string(dustdome::versionString()));
    app.require_subcommand(1);

    CommandContext ctx;
    addInfoCommand(app, ctx);

    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        return app.exit(e);
    } catch (const dustdome::Error& e) {
        std::fprintf(stderr, "dustdome: %s\n", e.what());
        return 1;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "dustdome: internal error: %s\n", e.what());
        return 2;
    }
    return ctx.exitCode;
}
