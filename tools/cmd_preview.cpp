#include "commands.h"

#include "dustdome/gl/context.h"
#include "dustdome/preview/app.h"
#include "dustdome/preview/bench.h"

#include <cstdio>
#include <memory>

namespace dustdome::tools {

void addPreviewCommands(CLI::App& app, CLI::App& bench, CommandContext&) {
    struct Options {
        preview::PreviewOptions preview;
        std::string show, ocio, shaderDir, script;
        bool noAdaptive = false;
    };
    auto o = std::make_shared<Options>();
    auto* p = app.add_subcommand("preview", "Live dome preview in a window (docs/preview.md)");
    p->add_option("show", o->show, "the show file")->required()->check(CLI::ExistingFile);
    p->add_option("--size", o->preview.size, "domemaster edge in pixels")
        ->check(CLI::Range(16, 8192));
    p->add_option("--quality", o->preview.quality, "draft, preview or final (the refined frame)")
        ->check(CLI::IsMember({"draft", "preview", "final"}));
    p->add_flag("--fullscreen", o->preview.fullscreen,
                "fullscreen on --monitor (a dome projector)");
    p->add_option("--monitor", o->preview.monitor, "monitor number for --fullscreen (0: primary)");
    p->add_option("--ocio", o->ocio, "a studio's OCIO config instead of $OCIO or the built-in one")
        ->check(CLI::ExistingFile);
    p->add_option(
         "--shader-dir", o->shaderDir,
         "source tree to read and reload the shaders from (preview, ray-caster, resampler)")
        ->check(CLI::ExistingDirectory);
    p->add_option("--script", o->script, "run these commands instead of the interactive loop")
        ->check(CLI::ExistingFile);
    p->add_flag("--perspective", o->preview.perspective, "start in the perspective view");
    p->add_flag("--direct", o->preview.directDome,
                "ray-cast the domemaster directly (faster; not through the batch renderer's cube faces)");
    p->add_flag("--no-adaptive", o->noAdaptive, "always render refined frames");
    p->callback([o] {
        preview::PreviewOptions opts = o->preview;
        opts.show = o->show;
        if (!o->ocio.empty()) opts.ocio = o->ocio;
        opts.shaderDir = o->shaderDir.empty() ? preview::defaultShaderDir()
                                              : std::optional<std::filesystem::path>(o->shaderDir);
        opts.adaptive = !o->noAdaptive && o->script.empty();
        preview::PreviewApp window(opts);
        if (o->script.empty())
            window.run();
        else
            window.runScript(o->script);
    });

    auto b = std::make_shared<preview::PreviewBenchOptions>();
    auto* pb = bench.add_subcommand(
        "preview", "Preview frame rate: 512^2 dome, draft, offscreen on the window's path");
    pb->add_option("--show", b->show, "show file")->check(CLI::ExistingFile);
    pb->add_option("--size", b->size, "domemaster edge")->check(CLI::Range(16, 8192));
    pb->add_option("--quality", b->quality, "draft, preview or final")
        ->check(CLI::IsMember({"draft", "preview", "final"}));
    pb->add_option("--frames", b->frames, "frames per run")->check(CLI::Range(1, 1000));
    pb->add_option("--repetitions", b->repetitions, "runs (medians over all frames)")
        ->check(CLI::Range(1, 100));
    pb->add_option("--tile", b->tileSize, "refinement tile edge in pixels")
        ->check(CLI::Range(8, 4096));
    pb->add_option("--budget", b->refineBudgetSeconds,
                   "seconds of refinement tiles per loop iteration")
        ->check(CLI::Range(0.0, 10.0));
    pb->add_flag("--direct", b->direct,
                 "ray-cast the domemaster directly instead of through cube faces (preview --direct)");
    pb->callback([b] {
        const auto ctx = gl::HeadlessContext::create();
        std::fputs(preview::formatPreviewBench(*b, preview::runPreviewBench(*b)).c_str(), stdout);
    });
}

}  // namespace dustdome::tools
