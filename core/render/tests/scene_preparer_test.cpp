// Between frames only what changed is recomputed (issue 7 item 5), counted.
#include "dustdome/render/scene_preparer.h"

#include "dustdome/base/error.h"
#include "dustdome/image/exr.h"
#include "dustdome/image/png.h"
#include "dustdome/volumes/volume_io.h"

#include <glm/gtc/quaternion.hpp>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>

#include <unistd.h>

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
    // One cache folder per process: CTest runs the cases in parallel, and a shared folder would
    // let one case's tables (or its clean-up) change another's counts.
    std::filesystem::path dir = std::filesystem::temp_directory_path() /
                                ("dustdome-preparer-cache-" + std::to_string(::getpid()));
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

TEST(ScenePreparer, AnimatedAlbedoAndGInterpolateCachedLatticeTables) {
    // Issue 7 item 5: "animated g or albedo use interpolated cached tables". Frames whose (a, g)
    // stay inside one lattice cell (0.05 steps) reuse its four corner tables: no Monte-Carlo run
    // after the first frame, one interpolation per frame.
    Fixture f;
    scene::SceneState s = baseState();
    s.nebula.optics.albedo = 0.61;
    s.nebula.optics.g = 0.61;
    f.preparer.prepare(s);
    const int computed = f.cache.computedCount();
    EXPECT_EQ(computed, 4) << "the four lattice corners around (0.61, 0.61)";
    for (int frame = 1; frame <= 3; ++frame) {
        s.nebula.optics.albedo = 0.61 + 0.01 * frame;
        s.nebula.optics.g = 0.61 + 0.008 * frame;
        f.preparer.prepare(s);
    }
    EXPECT_EQ(f.cache.computedCount(), computed) << "no table computed after the first frame";
    EXPECT_EQ(f.preparer.stats().tableBuilds, 4) << "one interpolated table per frame";
    EXPECT_EQ(f.preparer.stats().dustBuilds, 1);
    EXPECT_EQ(f.preparer.stats().illuminationBuilds, 1);
}

TEST(ScenePreparer, MultipleScatteringIsSolvedWhenTheLightChangesNeverForTheCamera) {
    // Issue 21 item 1: the object-space solution depends on the dust, the stars and the optics,
    // never on the camera; quality.multiple_scattering: hierarchy leaves it out.
    Fixture f;
    scene::SceneState s = baseState();
    s.multipleScattering = scene::MultipleScattering::Object;
    const RenderScene& first = f.preparer.prepare(s);
    ASSERT_NE(first.multipleScattering, nullptr);
    const MultipleScattering* ms = first.multipleScattering;
    EXPECT_EQ(f.preparer.stats().multipleScatteringSolves, 1);
    s.camera.position = {3, 2, 1};
    s.camera.orientation = glm::angleAxis(0.3, glm::dvec3(0, 1, 0));
    s.dome.tiltDeg = 20;
    EXPECT_EQ(f.preparer.prepare(s).multipleScattering, ms);
    EXPECT_EQ(f.preparer.stats().multipleScatteringSolves, 1) << "a camera move solves nothing";
    s.stars[0].position = {0.3, 0, 0};
    EXPECT_NE(f.preparer.prepare(s).multipleScattering, nullptr);
    EXPECT_EQ(f.preparer.stats().multipleScatteringSolves, 2) << "a moved star";
    s.nebula.optics.albedo = 0.7;
    f.preparer.prepare(s);
    EXPECT_EQ(f.preparer.stats().multipleScatteringSolves, 3) << "another albedo";
    s.multipleScattering = scene::MultipleScattering::Hierarchy;
    EXPECT_EQ(f.preparer.prepare(s).multipleScattering, nullptr) << "the paper's hierarchy instead";
    EXPECT_EQ(f.preparer.stats().multipleScatteringSolves, 3);
}

TEST(ScenePreparer, AShowsPerFrameAnimationRecomputesNothingOverManyFrames) {
    // A sequence of frames in which the camera flies, the star changes colour (temperature, then
    // an RGB tint) and luminosity, and R_V, density and density scale are animated: after the
    // first frame, nothing is rebuilt, and the same objects are handed to the ray-caster.
    Fixture f;
    scene::SceneState s = baseState();
    const RenderScene& first = f.preparer.prepare(s);
    const auto* dust = first.dust;
    const auto* depths = first.stars[0].illumination;
    const PrepareStats before = f.preparer.stats();
    for (int frame = 1; frame <= 6; ++frame) {
        s.camera.position = {0.5 * frame, 0.1 * frame, 6.0 - frame};
        s.camera.orientation = glm::angleAxis(0.1 * frame, glm::dvec3(0, 1, 0));
        s.stars[0].luminosity = 1.0 + frame;
        if (frame % 2) {
            s.stars[0].colorMode = scene::StarColorMode::Rgb;
            s.stars[0].rgb = {1.0, 0.9 - 0.05 * frame, 0.8};
        } else {
            s.stars[0].colorMode = scene::StarColorMode::Temperature;
            s.stars[0].temperatureK = 4000.0 + 1000.0 * frame;
        }
        s.nebula.optics.rv = 2.5 + 0.3 * frame;
        s.nebula.dust.density = 0.5 + 0.05 * frame;
        s.nebula.dust.densityScale = 1.0 + 0.2 * frame;
        s.nebula.interstellarExtinction = 0.01 * frame;
        const RenderScene& rs = f.preparer.prepare(s);
        EXPECT_EQ(rs.dust, dust);
        EXPECT_EQ(rs.stars[0].illumination, depths);
    }
    EXPECT_EQ(f.preparer.stats().dustBuilds, before.dustBuilds);
    EXPECT_EQ(f.preparer.stats().illuminationBuilds, before.illuminationBuilds);
    EXPECT_EQ(f.preparer.stats().tableBuilds, before.tableBuilds);
    EXPECT_EQ(f.preparer.stats().emissionBuilds, before.emissionBuilds);
}

namespace {
struct TempDir {
    std::filesystem::path path = std::filesystem::temp_directory_path() /
                                 ("dustdome-background-test-" + std::to_string(::getpid()));
    TempDir() { std::filesystem::create_directories(path); }
    ~TempDir() { std::filesystem::remove_all(path); }
};
}  // namespace

TEST(Background, PngIsDecodedAsSrgbAndTurned) {
    TempDir t;
    // 8 columns; column 0 red at full code value, column 1 half grey, the rest black.
    image::Image src(8, 2, {"R", "G", "B"});
    for (int y = 0; y < 2; ++y) {
        src.at(0, y, 0) = 1.0f;
        for (std::size_t c = 0; c < 3; ++c) src.at(1, y, c) = 0.5f;
    }
    const auto file = t.path / "sky.png";
    image::writePng(file, src, {.bitDepth = 16});
    scene::Background bg;
    bg.file = file.string();
    bg.exposure = 1;        // not applied here: RenderScene::backgroundGain carries it
    bg.rotationDeg = 90;    // a quarter of the width: 2 columns to the right
    const image::Image out = loadBackground(bg);
    ASSERT_EQ(out.width, 8);
    ASSERT_EQ(out.channels, (std::vector<std::string>{"R", "G", "B"}));
    EXPECT_FLOAT_EQ(out.at(2, 0, 0), 1.0f);
    EXPECT_FLOAT_EQ(out.at(2, 0, 1), 0.0f);
    // sRGB 0.5 is linear ((0.5 + 0.055) / 1.055)^2.4 = 0.21404 (IEC 61966-2-1); the 16-bit code
    // 32768/65535 is within 1e-5 of 0.5.
    EXPECT_NEAR(out.at(3, 1, 1), 0.214041, 1e-4);
    EXPECT_FLOAT_EQ(out.at(0, 0, 0), 0.0f);
}

TEST(Background, LoadedOnceAcrossFramesAndReloadedWhenChanged) {
    TempDir t;
    image::Image src(4, 2, {"R", "G", "B"});
    for (float& v : src.pixels) v = 0.25f;
    const auto file = t.path / "sky.exr";
    image::writeExr(file, src);
    Fixture f;
    scene::SceneState s = baseState();
    s.background.file = file.string();
    const RenderScene& first = f.preparer.prepare(s);
    ASSERT_NE(first.background, nullptr);
    EXPECT_FLOAT_EQ(first.background->at(1, 1, 2), 0.25f) << "EXR: linear, as it is";
    const auto* image = first.background;
    for (int frame = 1; frame < 4; ++frame) {
        s.camera.position.x = frame;
        EXPECT_EQ(f.preparer.prepare(s).background, image);
    }
    EXPECT_EQ(f.preparer.stats().backgroundLoads, 1);
    // The exposures are a gain where it is composited, not a new image: the background shows at
    // 2^background.exposure on the display whatever the camera's exposure (docs/color.md).
    s.background.exposure = -1;
    s.camera.exposure = 3;
    const RenderScene& exposed = f.preparer.prepare(s);
    EXPECT_EQ(exposed.background, image);
    EXPECT_DOUBLE_EQ(exposed.backgroundGain, std::exp2(-1.0 - 3.0));
    s.camera.metering = scene::Metering::Auto;
    s.camera.meteredExposure = -5;
    EXPECT_DOUBLE_EQ(f.preparer.prepare(s).backgroundGain, std::exp2(-1.0 - (3.0 - 5.0)));
    EXPECT_EQ(f.preparer.stats().backgroundLoads, 1);
    s.background.rotationDeg = 10;
    EXPECT_NE(f.preparer.prepare(s).background, nullptr);
    EXPECT_EQ(f.preparer.stats().backgroundLoads, 2);
    s.background.file.clear();
    EXPECT_EQ(f.preparer.prepare(s).background, nullptr);
}

TEST(Background, BadFilesAreNamed) {
    scene::Background bg;
    bg.file = "/nonexistent/sky.exr";
    try {
        loadBackground(bg);
        FAIL() << "no error";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("/nonexistent/sky.exr"), std::string::npos) << e.what();
    }
    bg.file = "/tmp/sky.jpg";
    try {
        loadBackground(bg);
        FAIL() << "no error";
    } catch (const Error& e) {
        EXPECT_EQ(std::string(e.what()), "background '/tmp/sky.jpg': unknown image type '.jpg' (EXR, PNG or TIFF)");
    }
}

TEST(ScenePreparer, AnEmissionFileMovedToAnotherBoxIsReadAgain) {
    // Issue 17 item 3: the emission key held the file and grid but not the box, so moving the
    // emission kept the grid of the old box (and its texture on the GPU).
    Fixture f;
    std::filesystem::create_directories(f.dir);
    const std::filesystem::path file = f.dir / "glow.json";
    volumes::Volume v;
    const volumes::Box box{{-1, -1, -1}, {2, 2, 2}};
    v.dust = volumes::DustGrid({4, 4, 4}, box, volumes::MemoryBudget::system());
    v.emission = volumes::EmissionGrid({4, 4, 4}, box, volumes::MemoryBudget::system());
    for (glm::vec3& e : v.emission->values()) e = glm::vec3(1.0f);
    volumes::writeVolume(file, v);
    scene::SceneState s = baseState();
    s.nebula.emission.kind = scene::VolumeSourceKind::File;
    s.nebula.emission.file = file.string();
    s.nebula.emission.box = {{-1, -1, -1}, {2, 2, 2}};
    const RenderScene& first = f.preparer.prepare(s);
    ASSERT_NE(first.emission, nullptr);
    EXPECT_EQ(first.emission->box().origin.x, -1.0);
    EXPECT_EQ(f.preparer.stats().emissionBuilds, 1);
    s.nebula.emission.box = {{0, -1, -1}, {1, 2, 2}};
    const RenderScene& moved = f.preparer.prepare(s);
    EXPECT_EQ(f.preparer.stats().emissionBuilds, 2);
    EXPECT_EQ(moved.emission->box().origin.x, 0.0);
    EXPECT_EQ(moved.emission->box().size.x, 1.0);
}
