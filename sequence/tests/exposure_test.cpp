// The exposure meter's reading of an image, its samples in time and the window hash that decides
// a metered frame's validity (exposure.h; docs/color.md "Exposure"). No GL.
#include "dustdome/sequence/exposure.h"

#include "dustdome/color/config.h"
#include "dustdome/color/processors.h"
#include "dustdome/sequence/frames.h"
#include "dustdome/timeline/show.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

namespace dustdome::sequence {
namespace {

// A domemaster-like image: a disc of coverage 1 in a square of coverage 0, grey `value` inside.
image::Image disc(int n, float value) {
    image::Image img(n, n, {"R", "G", "B", "A"});
    for (int y = 0; y < n; ++y)
        for (int x = 0; x < n; ++x) {
            const double dx = x + 0.5 - n / 2.0, dy = y + 0.5 - n / 2.0;
            const float a = dx * dx + dy * dy < n * n / 4.0 ? 1.0f : 0.0f;
            for (std::size_t c = 0; c < 3; ++c) img.at(x, y, c) = a * value;
            img.at(x, y, 3) = a;
        }
    return img;
}

TEST(Meter, AUniformNebulaIsBroughtToTheKey) {
    const MeterReading r = meterImage(disc(64, 0.02f), 16.0);
    ASSERT_FALSE(r.empty);  // 16: a bright target far above the key's exposure
    EXPECT_NEAR(r.logAverage, 0.02, 1e-6);
    EXPECT_NEAR(r.keyStops, std::log2(k_meterKey / 0.02), 1e-5);
    EXPECT_NEAR(r.whiteStops, std::log2(16.0 / 0.02), 1e-5);
    EXPECT_DOUBLE_EQ(r.stops, r.keyStops);
    EXPECT_DOUBLE_EQ(r.nebulaFraction, 1.0);
}

TEST(Meter, OutsideTheDomeAndEmptySkyAreNotMetered) {
    // Half of the disc black sky, half nebula at 0.02 with a colour: the sky (below 10^-3 of the
    // bright end) is not averaged in, the corners (coverage 0) are not the dome.
    image::Image img = disc(64, 0.0f);
    for (int y = 0; y < 64; ++y)
        for (int x = 32; x < 64; ++x)
            if (img.at(x, y, 3) > 0) {
                img.at(x, y, 0) = 0.01f;
                img.at(x, y, 1) = 0.02f;
                img.at(x, y, 2) = 0.04f;
            }
    const MeterReading r = meterImage(img, 16.0);
    const double y = 0.2126 * 0.01 + 0.7152 * 0.02 + 0.0722 * 0.04;  // BT.709 luminance
    EXPECT_NEAR(r.logAverage, y, 1e-6);
    EXPECT_NEAR(r.nebulaFraction, 0.5, 0.02);
}

TEST(Meter, TheBrightEndLimitsTheExposureSoThatAtMostATenthOfAPercentClips) {
    // 1% of the dome 500 times brighter than the rest: the key would clip it all; the white
    // limit brings the 99.9th percentile, inside that patch, to the bright target.
    image::Image img = disc(100, 0.02f);
    int bright = 0, dome = 0;
    for (int y = 0; y < 100; ++y)
        for (int x = 0; x < 100; ++x) {
            if (img.at(x, y, 3) == 0) continue;
            ++dome;
            if (dome % 100 == 0) {
                for (std::size_t c = 0; c < 3; ++c) img.at(x, y, c) = 10.0f;
                ++bright;
            }
        }
    const MeterReading r = meterImage(img, 16.0);
    EXPECT_NEAR(r.bright, 10.0, 1e-5);
    EXPECT_NEAR(r.whiteStops, std::log2(16.0 / 10.0), 1e-5);
    EXPECT_LT(r.whiteStops, r.keyStops);
    EXPECT_DOUBLE_EQ(r.stops, r.whiteStops);
    // The geometric mean over both populations (all within three decades of the bright end).
    EXPECT_NEAR(r.logAverage, std::exp((bright * std::log(10.0) + (dome - bright) * std::log(0.02)) / dome), 1e-6);
}

TEST(Meter, ABlackFrameHasNothingToMeter) {
    const MeterReading r = meterImage(disc(32, 0.0f), 16.0);
    EXPECT_TRUE(r.empty);
    EXPECT_EQ(r.stops, 0.0);
}

TEST(Meter, TheBrightTargetIsWhereTheViewReachesItsLevel) {
    const color::ColorConfig config = color::ColorConfig::builtin();
    scene::SceneState s;
    // The un-tone-mapped sRGB view encodes 1.0 as full code value and 2^(-1/8) as 0.96
    // (IEC 61966-2-1): its white is exactly 1.
    s.output.ocioView = "Un-tone-mapped";
    EXPECT_DOUBLE_EQ(displayLevel(config, s, 0.995), 1.0);
    // The default view (ACES 1.0 SDR) rolls off: the meter's target is the first probe grey that
    // reaches k_meterBrightDisplay in every channel, and the probe below it does not.
    s.output.ocioView.clear();
    const double w = displayLevel(config, s, k_meterBrightDisplay);
    image::Image probe(2, 1, {"R", "G", "B"});
    for (std::size_t c = 0; c < 3; ++c) {
        probe.at(0, 0, c) = float(w);
        probe.at(1, 0, c) = float(w * std::exp2(-1.0 / 8));
    }
    color::DisplayOptions o;
    o.premultipliedAlpha = false;
    color::DisplayTransform(config, o).apply(probe);
    EXPECT_GT(w, 1.0) << "ACES's shoulder lies above scene 1";
    EXPECT_LT(w, displayLevel(config, s, 0.995));
    bool below = false;
    for (std::size_t c = 0; c < 3; ++c) {
        EXPECT_GE(probe.at(0, 0, c), float(k_meterBrightDisplay));
        below = below || probe.at(1, 0, c) < float(k_meterBrightDisplay);
    }
    EXPECT_TRUE(below);
}

const char* k_show = R"(version: 1
show: {name: metered, fps: 24, frame_start: 0, frame_end: 239}
nebula:
  dust:
    box: {origin: [-1, -1, -1], size: [2, 2, 2]}
    generator: {resolution: 8}
stars:
  - name: s
    position: [0, 0, 0]
    luminosity:
      interp: linear
      keys: [{t: 0, value: 1}, {t: 9, value: 1}, {t: 9.5, value: 4}]
)";

timeline::Show show(const char* text = k_show) { return timeline::Show::parse(text, "metered.yaml", "/tmp"); }

TEST(MeterSamples, AGaussianOfHalfASecondOnAQuarterSecondGrid) {
    const timeline::Show s = show();
    const std::vector<MeterSample> samples = meterSamples(s, 100);
    // 24 fps: a sample every 6 frames, σ = 12 frames, within 3σ = 36 frames of frame 100.
    ASSERT_EQ(samples.size(), 12u);
    EXPECT_EQ(samples.front().frame, 66);
    EXPECT_EQ(samples.back().frame, 132);
    for (const MeterSample& m : samples) {
        EXPECT_EQ(m.frame % 6, 0);
        EXPECT_NEAR(m.weight, std::exp(-0.5 * std::pow((m.frame - 100) / 12.0, 2)), 1e-12);
    }
    // At the show's ends the window reads the scene as it holds beyond them, on the same grid:
    // the samples of a frame do not depend on frame_start or frame_end.
    EXPECT_EQ(meterSamples(s, 0).front().frame, -36);
    EXPECT_EQ(meterSamples(s, 0).back().frame, 36);
    EXPECT_EQ(meterSamples(s, 239).front().frame, 204);
    EXPECT_EQ(meterSamples(s, 239).back().frame, 270);
    EXPECT_EQ(meterSamples(s, -7).front().frame, -42);
}

TEST(MeterSamples, AFramesWindowChangesOnlyWhenWhatItsMeterReadsChanges) {
    // The star brightens from 9 s (frame 216) on in one show, from 9.2 s in the other: they
    // differ from the sample at frame 222 on, so the frames whose window (3σ = 36 frames)
    // reaches it change and the frames before do not.
    const timeline::Show a = show();
    std::string text = k_show;
    text.replace(text.find("{t: 9, value: 1}"), 16, "{t: 9.2, value: 1}");
    const timeline::Show b = show(text.c_str());
    for (std::int64_t f : {0, 100, 170, 185}) EXPECT_EQ(meteringWindow(a, f), meteringWindow(b, f)) << f;
    for (std::int64_t f : {186, 200, 239}) EXPECT_NE(meteringWindow(a, f), meteringWindow(b, f)) << f;
    // And so does the resume check's state hash (frames.h), through camera.metering_window.
    OutputSettings out;
    EXPECT_EQ(frameStateHash(expectedFrame(a, out, 100).parameters), frameStateHash(expectedFrame(b, out, 100).parameters));
    EXPECT_NE(frameStateHash(expectedFrame(a, out, 200).parameters), frameStateHash(expectedFrame(b, out, 200).parameters));
    // The exposure offset is the frame's own parameter, not its window's.
    std::string offset = k_show;
    offset += "camera:\n  exposure: {interp: linear, keys: [{t: 0, value: 0}, {t: 5, value: 0}, {t: 6, value: 1}]}\n";
    const timeline::Show c = show(offset.c_str());
    EXPECT_EQ(meteringWindow(a, 130), meteringWindow(c, 130));
    EXPECT_NE(frameStateHash(expectedFrame(a, out, 140).parameters), frameStateHash(expectedFrame(c, out, 140).parameters));
    EXPECT_EQ(frameStateHash(expectedFrame(a, out, 60).parameters), frameStateHash(expectedFrame(c, out, 60).parameters));
}

TEST(MeterSamples, MeteringOffHasNoWindowInTheState) {
    std::string text = k_show;
    text += "camera: {metering: off, exposure: -2}\n";
    const scene::SceneState s = show(text.c_str()).evaluateFrame(10);
    EXPECT_EQ(s.camera.metering, scene::Metering::Off);
    EXPECT_DOUBLE_EQ(scene::appliedExposure(s.camera), -2.0);
    EXPECT_EQ(show().evaluateFrame(10).camera.metering, scene::Metering::Auto) << "the show files' default";
}

}  // namespace
}  // namespace dustdome::sequence
