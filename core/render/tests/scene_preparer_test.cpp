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

// An object-space solution's φ0 (the fluence rate) at cell i of channel c.
static double fluence(const MultipleScattering& m, std::size_t c, std::size_t i) {
    return double(m.moments[c].values()[i].w);
}

// The largest |x_i − y_i| over the grid of channel c, against the largest |y_i|.
template <class F>
static std::pair<double, double> worstAndLargest(const MultipleScattering& m, std::size_t c, F&& difference) {
    double worst = 0.0, largest = 0.0;
    for (std::size_t i = 0; i < m.moments[c].values().size(); ++i) {
        worst = std::max(worst, std::abs(difference(i)));
        largest = std::max(largest, std::abs(fluence(m, c, i)));
    }
    return {worst, largest};
}

TEST(ScenePreparer, AStarsAnimatedLuminosityOrColourSumsItsSolutionWithoutTracingPhotons) {
    // Issue 21 item 7: the object-space solution is linear in each star's light (a photon's path
    // does not depend on it), so the preparer keeps one solution per star for unit light and an
    // animation of a star's luminosity or colour costs a weighted sum, not a solve. The sum is what
    // a fresh preparer gives at that frame (a frame does not depend on the frames rendered before
    // it, so a farm's chunks agree), and a star whose share of the light moves past a factor √2
    // is traced again (its photons follow its share).
    Fixture f;
    scene::SceneState s = baseState();
    s.quality = scene::QualityPreset::Draft;
    s.multipleScattering = scene::MultipleScattering::Object;
    scene::Star second = s.stars[0];
    second.position = {-0.8, 0.5, 0.2};
    second.colorMode = scene::StarColorMode::Rgb;
    second.rgb = {1.0, 0.8, 0.6};
    second.luminosity = 1.0;  // the two stars' shares near 1/2, the middle of their power of two
    s.stars.push_back(second);
    s.stars[0].colorMode = scene::StarColorMode::Rgb;
    s.stars[0].rgb = {0.8, 0.9, 1.0};
    const MultipleScatteringParams mp = multipleScatteringParams(scene::QualityPreset::Draft);
    const RenderScene& prepared = f.preparer.prepare(s);  // the preparer's scene, refilled by each prepare
    ASSERT_NE(prepared.multipleScattering, nullptr);
    const MultipleScattering before = *prepared.multipleScattering;
    const std::vector<std::uint64_t> blocksBefore = multipleScatteringBlocks(prepared, mp);
    EXPECT_EQ(f.preparer.stats().multipleScatteringStarSolves, 2);
    EXPECT_EQ(f.preparer.stats().multipleScatteringSolves, 1);
    EXPECT_EQ(f.preparer.stats().multipleScatteringSums, 1);

    // Star 0 brighter and bluer, its share of the light within the same power of two.
    s.stars[0].luminosity = 1.1;
    s.stars[0].rgb = {0.7, 0.9, 1.1};
    f.preparer.prepare(s);
    EXPECT_EQ(multipleScatteringBlocks(prepared, mp), blocksBefore) << "the test's premise: the same photons";
    EXPECT_EQ(f.preparer.stats().multipleScatteringStarSolves, 2) << "no photons traced for a luminosity";
    EXPECT_EQ(f.preparer.stats().multipleScatteringSolves, 1);
    EXPECT_EQ(f.preparer.stats().multipleScatteringSums, 2);
    ASSERT_NE(prepared.multipleScattering, nullptr);
    const MultipleScattering& after = *prepared.multipleScattering;
    EXPECT_NE(after.generation.value(), before.generation.value()) << "a new grid for the GPU to upload";
    // A fresh preparer at this frame gives the same grid, to float rounding.
    Fixture fresh;
    const MultipleScattering& direct = *fresh.preparer.prepare(s).multipleScattering;
    for (std::size_t c = 0; c < 3; ++c) {
        ASSERT_EQ(after.moments[c].values().size(), direct.moments[c].values().size());
        const auto [worst, largest] =
            worstAndLargest(direct, c, [&](std::size_t i) { return fluence(after, c, i) - fluence(direct, c, i); });
        ASSERT_GT(largest, 0.0);
        EXPECT_LE(worst, 1e-6 * largest) << "channel " << c << ": the sum against a fresh solve";
        const auto [moved, unused] =
            worstAndLargest(direct, c, [&](std::size_t i) { return fluence(after, c, i) - fluence(before, c, i); });
        EXPECT_GT(moved, 1e-3 * largest) << "channel " << c << ": the luminosity's change is in the sum";
    }

    // Linear in Φ_0: with star 0's light scaled by 1, 1.1 and 1.21, (c − b) = 1.1 (b − a) at every
    // cell and channel, to float rounding.
    s.stars[0].luminosity = 1.0;
    const MultipleScattering a = *f.preparer.prepare(s).multipleScattering;
    s.stars[0].luminosity = 1.1;
    const MultipleScattering b = *f.preparer.prepare(s).multipleScattering;
    s.stars[0].luminosity = 1.21;
    const MultipleScattering c2 = *f.preparer.prepare(s).multipleScattering;
    EXPECT_EQ(multipleScatteringBlocks(prepared, mp), blocksBefore);
    EXPECT_EQ(f.preparer.stats().multipleScatteringStarSolves, 2) << "still no photons traced";
    for (std::size_t c = 0; c < 3; ++c) {
        const auto [worst, largest] = worstAndLargest(c2, c, [&](std::size_t i) {
            return (fluence(c2, c, i) - fluence(b, c, i)) - 1.1 * (fluence(b, c, i) - fluence(a, c, i));
        });
        ASSERT_GT(largest, 0.0);
        EXPECT_LE(worst, 1e-5 * largest) << "channel " << c;
    }

    // Star 0 twenty times brighter: both stars' shares move past a factor √2 (star 0's toward
    // all the light, the second's toward its floor of a quarter of an equal share), so both are
    // traced again with their new photons.
    s.stars[0].luminosity = 20.0;
    f.preparer.prepare(s);
    const std::vector<std::uint64_t> blocksAfter = multipleScatteringBlocks(prepared, mp);
    EXPECT_GT(blocksAfter[0], blocksBefore[0]);
    EXPECT_LT(blocksAfter[1], blocksBefore[1]);
    EXPECT_EQ(f.preparer.stats().multipleScatteringStarSolves, 4);
    EXPECT_EQ(f.preparer.stats().multipleScatteringSolves, 2);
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
