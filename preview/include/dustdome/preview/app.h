#pragma once
// The live dome preview (docs/preview.md): a GLFW window (OpenGL 4.5 core) showing the show's
// current frame as a domemaster or a perspective view, rendered by the batch renderer's GPU path
// and shown through OCIO's GPU shader; transport, parameter overrides, a free camera whose pose
// is written into the show as keys, hot reload of the show file and of the shaders (the preview's,
// the ray-caster's and the fisheye resampler's), refined frames rendered in tiles between events.
// Driven by the keyboard and mouse (run()) or deterministically by commands (command(), the
// --script file), which the tests use.
#include "dustdome/image/exr.h"
#include "dustdome/preview/parameters.h"
#include "dustdome/preview/playback.h"
#include "dustdome/scene/scene.h"

#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

namespace dustdome::preview {

// The adaptive quality ladder (issue [preview] item 1: coarser while things move): level 0 is the
// refined frame; level k renders 1/2^k of the pixels per axis with a march step 2^k times longer
// (sequence::FrameRequest::coarseLevel), about 8^k times fewer samples.
inline constexpr int k_coarsestLevel = 3;

struct PreviewOptions {
    std::filesystem::path show;
    int size = 512;                 // domemaster edge in pixels
    std::string quality = "draft";  // draft, preview or final: the refined frame
    bool fullscreen = false;        // on monitor `monitor` (0: the primary)
    int monitor = 0;
    std::optional<std::filesystem::path> ocio;       // else $OCIO or the built-in config
    std::optional<std::filesystem::path> shaderDir;  // a source tree to reload shaders from
    bool adaptive = true;       // coarser frames while things move (scripts render refined frames)
    double stillSeconds = 0.3;  // without input this long, the refined frame follows
    // The refined frame is rendered in tiles of tileSize² pixels, about this much wall time of
    // tiles per loop iteration (at least one tile), so that input waits at most about that long.
    double refineBudgetSeconds = 1.0 / 30.0;
    int tileSize = 64;
    bool perspective = false;
    // Dome frames by DomePath::Direct (one ray per domemaster pixel) instead of the batch
    // renderer's cube faces: about 1.5 times fewer rays for a 180° dome, no resampling.
    bool directDome = false;
    bool verbose = true;  // a status line on stdout
};

// The source tree's shader folders when they exist (the build's source directory), else none.
std::optional<std::filesystem::path> defaultShaderDir();

class PreviewApp {
public:
    // Opens the window, loads the show and compiles the shaders. Throws dustdome::Error (no
    // display, no GL 4.5, a bad show, an unknown OCIO display or view).
    explicit PreviewApp(const PreviewOptions& options);
    ~PreviewApp();
    PreviewApp(const PreviewApp&) = delete;
    PreviewApp& operator=(const PreviewApp&) = delete;

    // The interactive loop, until the window closes or Esc.
    void run();
    // One iteration of it: events, file checks, a coarse frame after a change, or some tiles of
    // the refined frame once all is still (docs/preview.md "Adaptive quality").
    void iterate();
    // A key press as the window's key callback receives it (GLFW key and modifier codes).
    void pressKey(int glfwKey, int mods = 0);
    struct Refinement {
        bool active = false;  // a refined frame is being rendered in tiles
        int tilesDone = 0, tileCount = 0;
        bool coarseShown = false;          // the frame on screen is a coarse one
        int refinedFrames = 0;             // refinements completed
        double worstIterationSeconds = 0;  // the longest loop iteration of the last refinement
    };
    Refinement refinement() const;
    // Runs a script: one command per line ('#' starts a comment), then returns. Errors name the
    // file and line.
    void runScript(const std::filesystem::path& script);
    // One command (docs/preview.md "Scripts"): frame F, step N, play N, key next|prev,
    // loop IN OUT, set PARAM VALUE, reset PARAM|all, view dome|perspective, fly FORWARD RIGHT UP,
    // turn YAW PITCH, camera reset, keyframe, reload, render, screenshot PATH, quit.
    void command(std::string_view line);

    // Renders the current state (refined) and shows it.
    void renderAndShow();
    // The image area of the window framebuffer (glReadPixels), as shown: display-encoded values
    // in [0, 1] from the 8-bit framebuffer, channels R, G, B.
    image::Image screenshot();
    // Checks the show file and the shader files for changes; reloads what changed. Returns
    // whether something was reloaded (or failed to).
    bool pollFiles();

    const std::string& error() const;        // the error on screen; empty when none
    const scene::SceneState& state() const;  // evaluated, with the overrides applied
    Playback& playback();
    ParameterOverrides& overrides();
    bool quitRequested() const;

    struct Impl;

private:
    std::unique_ptr<Impl> m_impl;
};

}  // namespace dustdome::preview
