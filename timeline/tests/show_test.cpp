// Show files: loading, defaults, evaluation at and between keys, the shows/ folder and the docs.
#include "dustdome/timeline/show.h"
#include "dustdome/base/atomic_file.h"
#include "dustdome/scene/scene_json.h"
#include "dustdome/timeline/docs.h"
#include "dustdome/timeline/schema.h"

#include <cmath>
#include <filesystem>

#include "dustdome/optics/spectral_types.h"
#include "dustdome/testing/scratch.h"

#include <gtest/gtest.h>

#include <sstream>

#include <algorithm>
#include <glm/geometric.hpp>

namespace dustdome::timeline {
namespace {

Show parseShow(const std::string& text) {
    return Show::parse(text, "test.yaml", ".");
}

std::string errorOf(const std::string& text) {
    try {
        parseShow(text);
    } catch (const ShowError& e) {
        return e.what();
    }
    return "(no error)";
}

TEST(Show, DefaultsComeFromTheDeclarations) {
    const Show show = parseShow("show: {name: t, duration: 2}\n");
    const scene::SceneState s = show.evaluateFrame(0);
    EXPECT_EQ(s.show.fps, 30.0);
    EXPECT_EQ(show.firstFrame(), 0);
    EXPECT_EQ(show.lastFrame(), 59);
    EXPECT_EQ(s.dome.size, 1024);
    EXPECT_EQ(s.dome.fovDeg, 180.0);
    EXPECT_EQ(s.camera.position, glm::dvec3(0, 0, 10));
    EXPECT_EQ(s.camera.aim, scene::CameraAim::Orientation);
    EXPECT_EQ(s.nebula.optics.albedo, 0.6);
    EXPECT_EQ(s.nebula.optics.rv, 3.1);
    EXPECT_EQ(s.nebula.dust.kind, scene::VolumeSourceKind::Generator);
    EXPECT_EQ(s.nebula.dust.generator.resolution, 128);
    EXPECT_EQ(s.nebula.emission.kind, scene::VolumeSourceKind::None);
    EXPECT_EQ(s.quality, scene::QualityPreset::Preview);
    EXPECT_EQ(s.output.pattern, "{show}.{frame:05d}.{ext}");
    EXPECT_EQ(s.output.directory, "renders");
    EXPECT_TRUE(s.stars.empty());
    // A required parameter has no default; every numeric default lies in its declared range
    // (each component of a vector's), and an enum's default is one of its choices.
    int checked = 0;
    for (const ParamDecl& p : parameters()) {
        if (p.required) {
            EXPECT_TRUE(p.defaultValue.empty()) << p.path();
            continue;
        }
        const std::string text(p.defaultValue);
        switch (p.type) {
            case ParamType::Number:
            case ParamType::Integer: {
                if (text.empty()) break;
                const double v = std::stod(text);
                EXPECT_TRUE(p.range.contains(v)) << p.path() << " default " << text << " not " << p.range.describe();
                ++checked;
                break;
            }
            case ParamType::Vec3:
            case ParamType::Color: {
                if (text.empty()) break;
                // "[x, y, z]"
                std::string inner = text.substr(text.find('[') + 1, text.rfind(']') - text.find('[') - 1);
                std::replace(inner.begin(), inner.end(), ',', ' ');
                std::istringstream in(inner);
                double v = 0;
                int n = 0;
                while (in >> v) {
                    EXPECT_TRUE(p.range.contains(v)) << p.path() << " default " << text << " not " << p.range.describe();
                    ++n;
                }
                EXPECT_EQ(n, 3) << p.path() << " default " << text;
                ++checked;
                break;
            }
            case ParamType::Enum:
                if (text.empty()) break;
                EXPECT_NE(std::find(p.choices.begin(), p.choices.end(), text), p.choices.end())
                    << p.path() << " default " << text;
                ++checked;
                break;
            default:
                break;
        }
    }
    EXPECT_GT(checked, 20) << "the loop must reach the declared defaults";
}

// scene.h's member initializers are for C++ users; show files get the declared defaults. The
// two must agree, or a scene built in code would differ from an empty show.
TEST(Show, SceneStructDefaultsMatchTheDeclarations) {
    const Show show = parseShow("show: {name: t, duration: 2}\n");
    const scene::SceneState s = show.evaluateFrame(0);
    scene::SceneState expected;
    expected.show = show.info();
    expected.time = s.time;
    EXPECT_EQ(scene::toJson(s), scene::toJson(expected));
}

// Issue 22: `recipe` sets the generator's defaults and the keys given override it, whichever
// comes first in the file; resolution is not part of a recipe.
TEST(Show, GeneratorRecipeThenTheKeysGiven) {
    const Show show = parseShow(
        "show: {name: t, duration: 2}\n"
        "nebula: {dust: {generator: {noise_amplitude: 0.25, resolution: 64, recipe: filaments, "
        "seed: 9}}}\n");
    const scene::DustGeneratorRecipe& g = show.evaluateFrame(0).nebula.dust.generator;
    scene::DustGeneratorRecipe expected = scene::namedRecipe("filaments");
    EXPECT_NE(expected.noiseAmplitude, 0.25);
    expected.noiseAmplitude = 0.25;
    expected.resolution = 64;
    expected.seed = 9;
    scene::SceneState a, b;
    a.nebula.dust.generator = g;
    b.nebula.dust.generator = expected;
    EXPECT_EQ(scene::toJson(a), scene::toJson(b));
    // Each recipe is its own, and `bubble` is the default.
    for (const std::string& name : scene::recipeNames()) {
        const Show one = parseShow("show: {name: t, duration: 2}\nnebula: {dust: {generator: "
                                   "{recipe: " + name + "}}}\n");
        a.nebula.dust.generator = one.evaluateFrame(0).nebula.dust.generator;
        b.nebula.dust.generator = scene::namedRecipe(name);
        EXPECT_EQ(scene::toJson(a), scene::toJson(b)) << name;
    }
    b.nebula.dust.generator = scene::namedRecipe("bubble");
    a.nebula.dust.generator = parseShow("show: {name: t, duration: 2}\n")
                                  .evaluateFrame(0)
                                  .nebula.dust.generator;
    EXPECT_EQ(scene::toJson(a), scene::toJson(b));
}

TEST(Show, KeysInFramesAreHitExactly) {
    const Show show = parseShow(R"(
show: {name: t, fps: 24, frame_start: 1, frame_end: 1000000}
nebula:
  optics:
    albedo:
      keys:
        - {frame: 1, value: 0.1, interp: linear}
        - {frame: 37, value: 0.35}
        - {t: 100.5, value: 0.9}
        - {frame: 999999, value: 0.2}
)");
    EXPECT_EQ(show.frameCount(), 1000000);
    EXPECT_EQ(show.evaluateFrame(1).nebula.optics.albedo, 0.1);
    EXPECT_EQ(show.evaluateFrame(37).nebula.optics.albedo, 0.35);
    EXPECT_EQ(show.evaluateFrame(2412).nebula.optics.albedo, 0.9);  // 100.5 s at 24 fps
    EXPECT_EQ(show.evaluateFrame(999999).nebula.optics.albedo, 0.2);
    EXPECT_EQ(show.evaluateFrame(1000000).nebula.optics.albedo, 0.2);  // holds after the last
    EXPECT_EQ(show.evaluateFrame(0).nebula.optics.albedo, 0.1);        // and before the first
    const scene::SceneState s = show.evaluateFrame(999998);
    EXPECT_EQ(s.time.frame, 999998);
    EXPECT_EQ(s.time.seconds, 999998.0 / 24.0);  // t = frame / fps, not a sum of steps
    // Between the linear keys: halfway in frames is halfway in value.
    EXPECT_NEAR(show.evaluateFrame(19).nebula.optics.albedo, 0.225, 1e-15);
    // Bezier (the default) from frame 37 to 100.5 s: monotone, no overshoot.
    for (std::int64_t f = 37; f < 2412; f += 25) {
        const double a = show.evaluateFrame(f).nebula.optics.albedo;
        ASSERT_GE(a, 0.35) << f;
        ASSERT_LE(a, 0.9) << f;
    }
}

TEST(Show, NoOvershootAndContinuityThroughEvaluation) {
    const Show show = parseShow(R"(
show: {name: t, duration: 10}
nebula:
  dust:
    density_scale:
      keys: [{t: 0, value: 0}, {t: 1, value: 0.9}, {t: 2, value: 1}, {t: 6, value: 5}]
)");
    double prev = 0;
    for (std::int64_t f = 0; f < 300; ++f) {
        const double v = show.evaluateFrame(f).nebula.dust.densityScale;
        ASSERT_GE(v, prev) << f;
        ASSERT_LE(v, 5.0) << f;
        ASSERT_LT(v - prev, 0.2) << f;  // no jumps between frames
        prev = v;
    }
    EXPECT_EQ(show.evaluateTime(1.0).nebula.dust.densityScale, 0.9);
    EXPECT_EQ(show.animatedParameters(), std::vector<std::string>{"nebula.dust.density_scale"});
}

TEST(Show, LookAtCamera) {
    const Show show = parseShow(R"(
show: {name: t, duration: 4}
camera:
  position: {keys: [{t: 0, value: [0, 0, 10]}, {t: 4, value: [10, 0, 0]}], interp: linear}
  look_at: [0, 0, 0]
)");
    for (std::int64_t f : {0, 30, 77, 119}) {
        const scene::SceneState s = show.evaluateFrame(f);
        const glm::dvec3 forward = s.camera.orientation * glm::dvec3(0, 0, -1);
        const glm::dvec3 expected = glm::normalize(-s.camera.position);
        EXPECT_NEAR(glm::distance(forward, expected), 0.0, 1e-12) << f;
        EXPECT_GT((s.camera.orientation * glm::dvec3(0, 1, 0)).y, 0.999) << f;
    }
}

TEST(Show, LookAtTargetPassingThroughTheCamera) {
    // The target sweeps through the camera at t = 1: the camera keeps its direction of motion
    // rule and never produces NaN.
    const Show show = parseShow(R"(
show: {name: t, duration: 2}
camera:
  position: {keys: [{t: 0, value: [0, 0, 0]}, {t: 2, value: [0, 0, -2]}], interp: linear}
  look_at: {keys: [{t: 0, value: [0, 0, 1]}, {t: 2, value: [0, 0, -4]}], interp: linear}
)");
    for (std::int64_t f = 0; f < 60; ++f) {
        const glm::dquat q = show.evaluateFrame(f).camera.orientation;
        ASSERT_NEAR(glm::length(q), 1.0, 1e-12) << f;
    }
    const glm::dquat q = show.evaluateTime(2.0 / 3.0).camera.orientation;  // target == position
    EXPECT_NEAR(glm::distance(q * glm::dvec3(0, 0, -1), glm::dvec3(0, 0, -1)), 0.0, 1e-9);
}

TEST(Show, LookAtAlongTheUpVectorAndASingleKey) {
    const Show show = parseShow(R"(
show: {name: t, duration: 1}
camera:
  position: [1e-6, 0, 0]
  look_at: [1e-6, 1e9, 0]
  exposure: {keys: [{t: 0.5, value: 2}]}
)");
    const scene::SceneState s = show.evaluateFrame(10);
    const glm::dvec3 forward = s.camera.orientation * glm::dvec3(0, 0, -1);
    EXPECT_NEAR(glm::distance(forward, glm::dvec3(0, 1, 0)), 0.0, 1e-12);
    EXPECT_NEAR(glm::length(s.camera.orientation), 1.0, 1e-12);
    // A one-key curve is a constant: the same before, at and after its key.
    for (std::int64_t f : {0, 15, 29}) EXPECT_EQ(show.evaluateFrame(f).camera.exposure, 2.0);
    EXPECT_TRUE(show.animatedParameters().empty());
}

TEST(Show, ConstantSpeedCameraThroughEvaluation) {
    const Show show = parseShow(R"(
show: {name: t, fps: 10, duration: 6}
camera:
  position:
    keys:
      - {t: 0, value: [0, 0, 0]}
      - {t: 0.5, value: [5, 0, 0]}
      - {t: 5, value: [5, 0, 1]}
      - {t: 6, value: [5, 3, 1]}
    interp: linear
    constant_speed: true
)");
    // Path length 9 over 60 frames: at frame f the camera has travelled 0.15 f along the
    // polyline, whatever the keys' times.
    for (std::int64_t f = 0; f <= 60; ++f) {
        const double s = 0.15 * static_cast<double>(f);
        const glm::dvec3 expected = s <= 5   ? glm::dvec3(s, 0, 0)
                                    : s <= 6 ? glm::dvec3(5, 0, s - 5)
                                             : glm::dvec3(5, s - 6, 1);
        ASSERT_NEAR(glm::distance(show.evaluateFrame(f).camera.position, expected), 0.0, 1e-9) << f;
    }
}

TEST(Show, OrientationQuaternionAndStars) {
    const Show show = parseShow(R"(
show: {name: t, duration: 1}
camera:
  orientation:
    keys:
      - {t: 0, value: {w: 1, x: 0, y: 0, z: 0}}
      - {t: 1, value: [0.7071067811865476, 0, 0.7071067811865476, 0], interp: linear}
stars:
  - {name: a, spectral_type: B5V, luminosity: 830}
  - name: b
    temperature: {keys: [{t: 0, value: O5V}, {t: 1, value: 5772}], interp: step}
  - {name: c, color: [1, 0.5, 0.25]}
)");
    const scene::SceneState s = show.evaluateTime(0.5);
    const glm::dquat half = glm::angleAxis(glm::radians(45.0), glm::dvec3(0, 1, 0));
    EXPECT_NEAR(std::abs(glm::dot(s.camera.orientation, half)), 1.0, 1e-12);
    ASSERT_EQ(s.stars.size(), 3u);
    EXPECT_EQ(s.stars[0].temperatureK, 15700.0);
    EXPECT_EQ(s.stars[0].spectralType, "B5V");
    EXPECT_EQ(s.stars[0].luminosity, 830.0);
    EXPECT_EQ(s.stars[1].temperatureK, 41400.0);
    EXPECT_EQ(show.evaluateTime(1.0).stars[1].temperatureK, 5772.0);
    EXPECT_EQ(s.stars[2].colorMode, scene::StarColorMode::Rgb);
    EXPECT_EQ(s.stars[2].rgb, glm::dvec3(1, 0.5, 0.25));
}

TEST(Show, StarsTakeAnySpectralTypeAndLuminosityClassOfTheTablesOrATemperature) {
    // Issue 22 item 3: giants, supergiants and subtypes between the tables' entries
    // (optics/spectral_types.h), as a key or per key of an animated temperature.
    const Show show = parseShow(R"(
show: {name: t, duration: 1}
stars:
  - {name: a, spectral_type: K3III}
  - {name: b, spectral_type: M2Iab}
  - {name: c, spectral_type: B1V}
  - {name: d, temperature: 5800}
  - name: e
    temperature: {keys: [{t: 0, value: K0V}, {t: 1, value: B0.5Ia}]}
)");
    const scene::SceneState s = show.evaluateTime(0.0);
    ASSERT_EQ(s.stars.size(), 5u);
    EXPECT_EQ(s.stars[0].spectralType, "K3III");
    EXPECT_EQ(s.stars[0].temperatureK, *optics::spectralTypeTemperature("K3III"));
    EXPECT_NEAR(s.stars[0].temperatureK, 4273.6, 0.1);  // a third of the way from K2III to K5III in ln T
    EXPECT_EQ(s.stars[1].temperatureK, 3370.0);
    EXPECT_EQ(s.stars[2].temperatureK, 26000.0);
    EXPECT_EQ(s.stars[3].temperatureK, 5800.0);
    EXPECT_EQ(s.stars[4].temperatureK, 5280.0);
    EXPECT_EQ(show.evaluateTime(1.0).stars[4].temperatureK, *optics::spectralTypeTemperature("B0.5Ia"));
}

TEST(Show, ReportsEveryErrorInFileOrder) {
    EXPECT_EQ(errorOf("show: {name: t, duration: 1}\n"
                      "nebula:\n"
                      "  optics: {albedo: 2, g: 1}\n"
                      "dome: {sise: 4}\n"),
              "test.yaml:3:20: error: 'nebula.optics.albedo' (2) must be in [0, 1]\n"
              "test.yaml:3:26: error: 'nebula.optics.g' (1) must be in (-1, 1)\n"
              "test.yaml:4:8: error: unknown key 'sise' in 'dome' (did you mean 'size'?)");
}

TEST(Show, PathsResolveAgainstTheShowFolder) {
    const Show show =
        Show::parse("show: {name: t, duration: 1}\noutput: {directory: out}\n", "x/y.yaml", "x");
    EXPECT_EQ(show.evaluateFrame(0).output.directory, "x/out");
}

TEST(Show, EveryShowInShowsValidates) {
    int count = 0;
    for (const auto& entry : std::filesystem::directory_iterator("shows")) {
        if (entry.path().extension() != ".yaml") continue;
        ++count;
        try {
            const Show show = Show::load(entry.path());
            const scene::SceneState s = show.evaluateFrame(show.lastFrame());
            EXPECT_FALSE(s.show.name.empty());
        } catch (const Error& e) {
            ADD_FAILURE() << e.what();
        }
    }
    EXPECT_GE(count, 3);
}

// The documentation's complete example is a valid show, and its reference is up to date.
TEST(Docs, ShowFormatIsCurrentAndItsExampleValidates) {
    const std::string doc = readFile("docs/show-format.md");
    const auto fresh = updateShowFormatDocument(doc);
    ASSERT_TRUE(fresh.has_value()) << "generated-section markers missing";
    EXPECT_TRUE(*fresh == doc) << "docs/show-format.md is out of date: run "
                                  "dustdome docs show-format --update docs/show-format.md";
    const std::string begin = "<!-- complete example -->\n```yaml\n";
    const std::size_t b = doc.find(begin);
    ASSERT_NE(b, std::string::npos);
    const std::size_t e = doc.find("```", b + begin.size());
    const std::string example = doc.substr(b + begin.size(), e - b - begin.size());
    try {
        const Show show = Show::parse(example, "docs/show-format.md(example)", "shows");
        EXPECT_GE(show.animatedParameters().size(), 5u);
    } catch (const Error& ex) {
        ADD_FAILURE() << ex.what();
    }
}

}  // namespace
}  // namespace dustdome::timeline

namespace dustdome::timeline {
namespace {
TEST(Show, BackgroundKeysResolveTheFileAgainstTheShowFolder) {
    // The file must exist when the show is loaded (issue 18: validate did not check it).
    const dustdome::testing::Scratch scratch("timeline", "background");
    std::filesystem::create_directories(scratch.dir / "sky");
    writeFileAtomically(scratch.dir / "sky" / "stars.exr", "");
    const Show show = Show::parse(
        "show: {name: t, duration: 1}\nbackground: {file: sky/stars.exr, exposure: -2, rotation: "
        "45}\n",
        "test.yaml", scratch.dir);
    const scene::SceneState s = show.evaluateFrame(0);
    EXPECT_EQ(s.background.file, (scratch.dir / "sky" / "stars.exr").generic_string());
    EXPECT_DOUBLE_EQ(s.background.exposure, -2.0);
    EXPECT_DOUBLE_EQ(s.background.rotationDeg, 45.0);
    EXPECT_EQ(parseShow("show: {name: t, duration: 1}\n").evaluateFrame(0).background.file, "");
    EXPECT_NE(errorOf("show: {name: t, duration: 1}\nbackground: {rotation: 400}\n").find("background.rotation"),
              std::string::npos);
}
}  // namespace
}  // namespace dustdome::timeline
