// The lit volume (issue 19; DESIGN.md "Where the model is evaluated") against the exact
// per-sample source on every scene of the accuracy report with the table's optics (a = g = 0.6,
// docs/accuracy.md: the nebulae at τ 0.1, 1, 10 × smooth, clumpy × camera outside, inside, the
// spheres and the half sphere): the same CPU reference renderer both ways, so that
// what differs is only where the source is evaluated. Issue 19's bar: at most 1% relative RMS
// over the image and 3% in its worst 8×8 block (render::imageError).
#include "dustdome/accuracy/report.h"
#include "dustdome/optics/table_cache.h"
#include "dustdome/render/bench.h"
#include "dustdome/render/cpu_renderer.h"
#include "dustdome/render/scene_preparer.h"
#include "dustdome/testing/scratch.h"

#include <gtest/gtest.h>

using namespace dustdome;

TEST(LitVolume, MatchesTheExactSourceOnEveryAccuracyScene) {
    const dustdome::testing::Scratch scratch("accuracy", "lit-volume-tables");
    optics::ScatteringTableCache cache(scratch.dir);
    // The report's grid (1001 τ rows to 10, 72 μ bins) with a fifth of its photons. The table's
    // noise enters the two sources differently (T/τ at the voxel's τ against T at the sample's):
    // with 4000 photons a row the worst block of one scene reached 3.3%, with 20000 2.0%.
    optics::ScatteringTableParams p;
    p.grid = {.tauCount = 1001, .tauMin = 0, .tauMax = 10, .muBins = 72};
    p.photons = 20000;
    const auto table = cache.get(p);
    for (const accuracy::AccuracySceneSpec& spec : accuracy::accuracyScenes()) {
        if (spec.albedo != 0.6 || spec.g != 0.6) continue;  // another table's optics
        const auto scene = accuracy::makeAccuracyScene(spec, *table, 32, 48);
        for (const scene::QualityPreset preset : {scene::QualityPreset::Draft, scene::QualityPreset::Final}) {
            render::MarchSettings s = render::presetSettings(preset);
            s.multiresLevels = 0;
            s.drawStars = false;
            const image::Image lit = render::renderCpu(scene->scene, scene->view, s);
            s.exactSource = true;
            const image::Image exact = render::renderCpu(scene->scene, scene->view, s);
            const render::ImageError e = render::imageError(lit, exact);
            const std::string what = spec.name() + ", " + std::string(scene::toString(preset));
            RecordProperty(what + " rms", std::to_string(e.rms));
            RecordProperty(what + " worst block", std::to_string(e.worstBlock));
            EXPECT_LE(e.rms, 0.01) << what;
            EXPECT_LE(e.worstBlock, 0.03) << what;
        }
    }
}
