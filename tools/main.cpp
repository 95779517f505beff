#include "commands.h"

#include "dustdome/base/error.h"
#include "dustdome/base/version.h"
#include "dustdome/image/exr.h"

#include <malloc.h>

#include <cstdio>
#include <exception>
#include <string>

int main(int argc, char** argv) {
    using namespace dustdome::tools;
    CLI::App app{"dustdome: physically based nebulae for planetarium domes"};
    app.set_version_flag("--version", std::string(dustdome::versionString()));
    app.require_subcommand(1);

    dustdome::image::setExrThreadCount(0);  // one EXR thread per hardware thread
    // Keep freed memory for the next frame instead of returning it to the kernel: glibc maps
    // blocks above a few MB afresh and unmaps them on free, so each frame's faces, read-backs
    // and staging buffers page-faulted in again. On the development VM a page fault is costly
    // (15% of a 2K frame's time in exc_page_fault); this made a 2K draft frame 5.2 s → 4.0 s
    // (docs/performance.md "Sequence"). RSS stays at its peak, which the frame reaches anyway.
    mallopt(M_MMAP_THRESHOLD, 1 << 30);
    mallopt(M_TRIM_THRESHOLD, 1 << 30);

    CommandContext ctx;
    CLI::App* bench = app.add_subcommand("bench", "Benchmarks; record their figures in docs/performance.md");
    bench->require_subcommand(1);
    addInfoCommands(app, *bench, ctx);
    addRenderCommands(app, *bench, ctx);
    addVolumeCommands(app, *bench, ctx);
    addFisheyeCommands(app, *bench, ctx);
    addOpticsCommands(app, *bench, ctx);
    addTimelineCommands(app, *bench, ctx);
    addSequenceCommands(app, *bench, ctx);
    addAccuracyCommands(app, *bench, ctx);
    addFarmCommands(app, *bench, ctx);
    addPreviewCommands(app, *bench, ctx);
    addReconstructCommands(app, *bench, ctx);
    addSkyCommands(app, *bench, ctx);

    // Exit statuses, the same for every command (README "Exit status"; issue 20: a missing
    // file exited 105, other errors 1).
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        const int help = app.exit(e);  // prints the message (or the help, status 0)
        if (help == 0) return k_exitOk;
        // A value the command refuses (a missing file, a number out of range) is bad input,
        // like a bad show; a command line that does not parse is a usage error.
        const bool badValue = dynamic_cast<const CLI::ValidationError*>(&e) ||
                              dynamic_cast<const CLI::ConversionError*>(&e);
        return badValue ? k_exitError : k_exitUsage;
    } catch (const dustdome::InputError& e) {
        std::fprintf(stderr, "%s\n", e.what());  // already "file:line:col: error: ..."
        return k_exitError;
    } catch (const dustdome::Error& e) {
        std::fprintf(stderr, "dustdome: error: %s\n", e.what());
        return k_exitError;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "dustdome: internal error: %s\n", e.what());
        return k_exitInternal;
    }
    return ctx.exitCode;
}
