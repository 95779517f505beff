#include "dustdome/accuracy/report.h"
#include "dustdome/optics/table_cache.h"
#include "dustdome/render/bench.h"
#include "dustdome/render/cpu_renderer.h"
#include "dustdome/render/scene_preparer.h"
#include <gtest/gtest.h>
#include <cstdio>
using namespace dustdome;
TEST(DbgLit, Scenes) {
    optics::ScatteringTableCache cache;
    optics::ScatteringTableParams p; p.grid = {.tauCount = 1001, .tauMin = 0, .tauMax = 10, .muBins = 72}; p.photons = 20000;
    const auto table = cache.get(p);
    for (const accuracy::AccuracySceneSpec& spec : accuracy::accuracyScenes()) {
        auto sc = accuracy::makeAccuracyScene(spec, *table, 32, 48);
        render::MarchSettings s = render::presetSettings(scene::QualityPreset::Draft);
        s.drawStars = false;
        const image::Image lit = render::renderCpu(sc->scene, sc->view, s);
        s.exactSource = true;
        const image::Image ex = render::renderCpu(sc->scene, sc->view, s);
        const render::ImageError e = render::imageError(lit, ex);
        std::printf("%-28s rms %.3f%% worst %.3f%%\n", spec.name().c_str(), 100.0*e.rms, 100.0*e.worstBlock);
    }
}
#include "dustdome/gl/context.h"
#include "dustdome/render/gpu_renderer.h"
TEST(DbgLit, Gpu) {
    auto ctx = gl::HeadlessContext::create();
    render::GpuRenderer gpu;
    optics::ScatteringTableCache cache;
    optics::ScatteringTableParams p; p.grid = {.tauCount = 1001, .tauMin = 0, .tauMax = 10, .muBins = 72}; p.photons = 20000;
    const auto table = cache.get(p);
    for (const accuracy::AccuracySceneSpec& spec : accuracy::accuracyScenes()) {
        auto sc = accuracy::makeAccuracyScene(spec, *table, 32, 48);
        render::MarchSettings s = render::presetSettings(scene::QualityPreset::Draft);
        s.drawStars = false;
        const image::Image lit = gpu.render(sc->scene, sc->view, s);
        s.exactSource = true;
        const image::Image ex = gpu.render(sc->scene, sc->view, s);
        render::RenderScene withTable = sc->scene; withTable.optics.channelTable = gpu.channelTable();
        s.exactSource = false;
        const image::Image cpuLit = render::renderCpu(withTable, sc->view, s);
        const render::ImageError e = render::imageError(lit, ex), c = render::imageError(cpuLit, lit);
        std::printf("GPU %-28s rms %.3f%% worst %.3f%%   cpu-vs-gpu lit %.4f%%\n", spec.name().c_str(), 100.0*e.rms, 100.0*e.worstBlock, 100.0*c.rms);
    }
}
