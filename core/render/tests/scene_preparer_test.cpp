// Between frames only what changed is recomputed (issue 7 item 5), counted.
#include "dustdome/render/scene_preparer.h"

#include <gtest/gtest.h>

#include <filesystem>

using namespace dustdome;
using namespace dustdome::render;

namespace {
scene::SceneState baseState() {
    scene::SceneState s;
    s.nebula.dust.kind = scene::VolumeSourceKind::Generator;
    s.nebula.dust.generator.resolution = 24;
    s.nebula.dust.box = {{-2, -2, -2}, {4, 4, 4}};
    s.nebula.dust.density = 0.5;
    s.nebula.optics = {0.6, 0.6, 3.1};
    scene::Star star;
    star.position = {0.1, 0, 0};
    star.temperatureK = 15700;
    s.stars = {star};
    return s;
}

struct Fixture {
    std::filesystem::path dir = std::filesystem::temp_directory_path() / "dustdome-preparer-cache";
    optics::ScatteringTableCache cache{dir};
    optics::ScatteringTableParams params = [] {
        optics::ScatteringTableParams p;
        p.grid = {.tauCount = 11, .tauMin = 0, .tauMax = 10, .muBins = 12};
        p.photons = 500;
        return p;
    }();
    ScenePreparer preparer{cache, 3, params};
    ~Fixture() { std::filesystem::remove_all(dir); }
};
}  // namespace

TEST(ScenePreparer, PerFrameParametersRecomputeNothing) {
    Fixture f;
    scene::SceneState s = baseState();
    const RenderScene& first = f.preparer.prepare(s);
    EXPECT_EQ(f.preparer.stats().dustBuilds, 1);
    EXPECT_EQ(f.preparer.stats().illuminationBuilds, 1);
    EXPECT_EQ(f.preparer.stats().tableBuilds, 1);
    const auto* table = first.optics.table;
    const auto* depths = first.stars[0].illumination;

    s.camera.position = {3, 2, 1};
    s.stars[0].temperatureK = 5772;
    s.stars[0].luminosity = 40;
    s.nebula.optics.rv = 5.0;
    s.nebula.dust.densityScale = 2.5;
    s.nebula.dust.density = 0.7;
    s.dome.tiltDeg = 20;
    const RenderScene& second = f.preparer.prepare(s);
    EXPECT_EQ(f.preparer.stats().dustBuilds, 1);
    EXPECT_EQ(f.preparer.stats().illuminationBuilds, 1);
    EXPECT_EQ(f.preparer.stats().tableBuilds, 1);
    EXPECT_EQ(second.optics.table, table) << "the same table object: the GPU keeps its upload";
    EXPECT_EQ(second.stars[0].illumination, depths);
    EXPECT_DOUBLE_EQ(second.optics.densityScale, 0.7 * 2.5);
    EXPECT_DOUBLE_EQ(second.stars[0].luminosity.g, 40.0) << "V carries the luminosity";
    EXPECT_NEAR(second.optics.extinctionRatio.b, 1.2, 0.01) << "R_V = 5: A_B/A_V = 1.2";
}

TEST(ScenePreparer, MovedStarsAndReshapedDustRecomputeTheirPart) {
    Fixture f;
    scene::SceneState s = baseState();
    scene::Star second = s.stars[0];
    second.position = {-0.5, 0.2, 0.3};
    s.stars.push_back(second);
    f.preparer.prepare(s);
    EXPECT_EQ(f.preparer.stats().illuminationBuilds, 2);

    s.stars[1].position = {-0.4, 0.2, 0.3};  // one star moves
    f.preparer.prepare(s);
    EXPECT_EQ(f.preparer.stats().illuminationBuilds, 3);
    EXPECT_EQ(f.preparer.stats().dustBuilds, 1);

    s.nebula.optics.albedo = 0.55;  // a table interpolated from the lattice, no volume work
    f.preparer.prepare(s);
    EXPECT_EQ(f.preparer.stats().tableBuilds, 2);
    EXPECT_EQ(f.preparer.stats().illuminationBuilds, 3);

    s.nebula.dust.generator.seed = 99;  // reshaped dust: the volume and every star's depths
    f.preparer.prepare(s);
    EXPECT_EQ(f.preparer.stats().dustBuilds, 2);
    EXPECT_EQ(f.preparer.stats().illuminationBuilds, 5);
}
