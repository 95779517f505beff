#include "commands.h"

#include "dustdome/gl/context.h"
#include "dustdome/preview/app.h"
#include "dustdome/preview/bench.h"
#include "dustdome/preview/camera_import.h"
#include "dustdome/preview/show_edit.h"
#include "dustdome/timeline/show.h"

#include <glm/geometric.hpp>
#include <glm/gtc/quaternion.hpp>

#include <algorithm>

#include <cstdio>
#include <memory>

namespace dustdome::tools {

namespace {

// `dustdome camera import PATH --show SHOW`: a camera path's keys into the show (issue 20 item 9).
void importCamera(const std::string& pathFile, const std::string& showFile, const std::string& order) {
    const timeline::Show show = timeline::Show::load(showFile);
    const std::vector<preview::CameraPathSample> path =
        preview::readCameraPath(pathFile, show.info().fps, order);
    std::vector<preview::CameraKey> keys;
    for (const preview::CameraPathSample& s : path) {
        preview::CameraKey k;
        k.frame = s.frame;
        k.position = s.position;
        k.orientation = s.orientation;
        // A look-at show keeps aiming at a point: on the imported view axis, at the distance of
        // the show's target at that frame (as the preview's keys).
        const scene::SceneState st = show.evaluateFrame(s.frame);
        const double d = std::max(1e-3, glm::length(st.camera.target - st.camera.position));
        k.lookAt = s.position + s.orientation * glm::dvec3(0, 0, -d);
        keys.push_back(k);
    }
    preview::writeCameraKeyframes(showFile, keys);
    std::printf("wrote %zu camera keys (frames %lld to %lld) from %s into %s\n", keys.size(),
                static_cast<long long>(keys.front().frame), static_cast<long long>(keys.back().frame),
                pathFile.c_str(), showFile.c_str());
}

}  // namespace

void addPreviewCommands(CLI::App& app, CLI::App& bench, CommandContext&) {
    {
        auto* camera = app.add_subcommand("camera", "Camera paths from other tools");
        camera->require_subcommand(1);
        auto* imp = camera->add_subcommand(
            "import", "A Nuke/Houdini .chan file or a CSV of time, position and rotation as keys in a show "
                      "(docs/rendering-shows.md)");
        auto pathFile = std::make_shared<std::string>(), showFile = std::make_shared<std::string>();
        auto order = std::make_shared<std::string>("zxy");
        imp->add_option("path", *pathFile, "the camera path (.chan or .csv)")->required()->check(CLI::ExistingFile);
        imp->add_option("--show", *showFile, "the show file to write the keys into")->required()->check(CLI::ExistingFile);
        imp->add_option("--rotation-order", *order, "Euler order, the first axis applied first (Nuke's default: zxy)")
            ->capture_default_str();
        imp->callback([pathFile, showFile, order] { importCamera(*pathFile, *showFile, *order); });
    }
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
