// The exposure meter through the frame pipeline (GL, llvmpipe here): what it meters scales with
// the light, a still scene is metered once, and a sudden change is spread over time.
#include "dustdome/sequence/exposure.h"

#include "dustdome/sequence/frame_renderer.h"
#include "dustdome/timeline/show.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <string>

#include <unistd.h>

namespace dustdome::sequence {
namespace {
namespace fs = std::filesystem;

const char* k_show = R"(version: 1
show: {name: metered, fps: 8, frame_start: 0, frame_end: 47}
camera: {position: [0, 0, 2.5], look_at: [0, 0, 0]}
nebula:
  dust:
    density: 1.5
    box: {origin: [-1, -1, -1], size: [2, 2, 2]}
    generator: {resolution: 16}
stars:
  - name: s
    position: [0, 0, 0]
    luminosity: LUMINOSITY
)";

class Meter : public ::testing::Test {
protected:
    void SetUp() override {
        dir = fs::temp_directory_path() / ("dustdome-meter-test-" + std::to_string(::getpid()));
        fs::create_directories(dir);
        ::setenv("DUSTDOME_CACHE_DIR", (dir / "cache").c_str(), 1);
    }
    void TearDown() override { fs::remove_all(dir); }
    static timeline::Show show(const std::string& luminosity) {
        std::string text = k_show;
        text.replace(text.find("LUMINOSITY"), 10, luminosity);
        return timeline::Show::parse(text, "metered.yaml", "/tmp");
    }
    static FrameRendererOptions options() {
        FrameRendererOptions o;
        o.tableParams.grid = {.tauCount = 11, .tauMin = 0, .tauMax = 10, .muBins = 12};
        o.tableParams.photons = 500;
        return o;
    }
    fs::path dir;
};

TEST_F(Meter, EightTimesTheLightIsThreeStopsLessAndAStillSceneIsMeteredOnce) {
    FrameRenderer renderer(options());
    ExposureMeter meter(renderer);
    const timeline::Show dim = show("1"), bright = show("8");
    scene::SceneState a = dim.evaluateFrame(20), b = bright.evaluateFrame(20);
    meter.meter(dim, a);
    EXPECT_EQ(meter.framesRendered(), 1) << "every sample of a still scene is the same meter frame";
    meter.meter(bright, b);
    EXPECT_EQ(meter.framesRendered(), 2);
    // Single scattering is linear in the star's flux (paper 000 eq. 2): the key and the white
    // limit both move by log2(8); float rounding in the march is far below 1e-3 stops.
    EXPECT_NEAR(a.camera.meteredExposure - b.camera.meteredExposure, 3.0, 1e-3);
    const MeterReading r = meter.read(a);
    ASSERT_FALSE(r.empty);
    EXPECT_NEAR(a.camera.meteredExposure, r.stops, 1e-9) << "a still scene: the smoothing changes nothing";
    EXPECT_GT(r.nebulaFraction, 0.05);
}

TEST_F(Meter, ASuddenBrighteningIsSpreadOverTime) {
    // ×16 in one frame at 3 s: 4 stops less exposure, reached smoothly (the Gaussian of σ = 0.5 s
    // moves at most 4 · 1/(σ√(2π)) = 3.19 stops per second, 0.40 per frame at 8 fps), and only
    // within 3σ of the step.
    const timeline::Show s = show("{keys: [{t: 0, value: 1, interp: step}, {t: 3, value: 16}]}");
    FrameRenderer renderer(options());
    ExposureMeter meter(renderer);
    std::vector<double> e;
    for (std::int64_t f = 0; f <= 47; ++f) {
        scene::SceneState st = s.evaluateFrame(f);
        meter.meter(s, st);
        e.push_back(st.camera.meteredExposure);
    }
    EXPECT_LE(meter.framesRendered(), 2) << "two distinct scenes";
    for (std::size_t f = 1; f < e.size(); ++f) EXPECT_LE(std::abs(e[f] - e[f - 1]), 0.40 + 1e-3) << f;
    EXPECT_NEAR(e[11] - e[36], 4.0, 1e-3) << "1.5 s either side of the step: the two scenes' own meters";
    EXPECT_NEAR(e[0], e[11], 1e-9);
    EXPECT_GT(e[20] - e[28], 1.0) << "in between, the change is under way";
}

}  // namespace
}  // namespace dustdome::sequence
