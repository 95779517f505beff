#include "dustdome/color/processors.h"
#include "dustdome/base/error.h"
#include "dustdome/image/png.h"

#include "dustdome/testing/error_of.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <filesystem>
#include <limits>

using namespace dustdome;
using namespace dustdome::color;

namespace {
using dustdome::testing::errorOf;

std::array<float, 3> convert(const SceneLinearTransform& t, std::array<float, 3> rgb) {
    t.applyRGB(rgb.data(), 1);
    return rgb;
}
std::array<float, 3> convert(const DisplayTransform& t, std::array<float, 3> rgb) {
    t.applyRGB(rgb.data(), 1);
    return rgb;
}

// IEC 61966-2-1 (sRGB) encoding of a linear value.
double srgbEncode(double v) {
    return v <= 0.0031308 ? 12.92 * v : 1.055 * std::pow(v, 1 / 2.4) - 0.055;
}

// OCIO evaluates these chains in float: a few matrix products of values near 1, each off by
// about one ulp (6e-8), and the builtins' Bradford matrices carry the published matrix's
// rounding; 2e-6 is a few float ulps at 1 with room for the 15-digit published constants.
constexpr float k_matrixTol = 2e-6f;

// Linear Rec.709/sRGB (D65) → ACES2065-1 (AP0, ACES white), Bradford adaptation: the
// to_scene_reference matrix of the Academy's ACES CG config v1.0.0 'Linear Rec.709 (sRGB)'
// (colour-science gives the same from BT.709 and ST 2065-1 primaries). Row-major.
constexpr double k_rec709ToAp0[3][3] = {{0.439632981919492, 0.382988698151554, 0.177378319928956},
                                        {0.089776442958842, 0.813439428748978, 0.096784128292177},
                                        {0.017541170383173, 0.111546553302387, 0.870912276314442}};
// Linear Rec.709 → ACEScg (AP1): the matrix above followed by ACES TB-2014-004's AP0 → AP1.
constexpr double k_rec709ToAp1[3][3] = {{0.613097402379707, 0.339523146156163, 0.047379451364133},
                                        {0.070193722465476, 0.916353879032696, 0.013452398501823},
                                        {0.020615592870732, 0.109569772924858, 0.869814634204413}};

void expectMatrix(const SceneLinearTransform& t, const double (&m)[3][3]) {
    for (int c = 0; c < 3; ++c) {
        std::array<float, 3> in{0, 0, 0};
        in[std::size_t(c)] = 1;
        const auto out = convert(t, in);
        for (int r = 0; r < 3; ++r)
            EXPECT_NEAR(out[std::size_t(r)], m[r][c], k_matrixTol)
                << t.space() << " column " << c << " row " << r;
    }
}
}  // namespace

TEST(ColorProcessors, WorkingSpaceToAces2065MatchesThePublishedMatrix) {
    const SceneLinearTransform t(ColorConfig::builtin());
    EXPECT_EQ(t.space(), "ACES2065-1");
    expectMatrix(t, k_rec709ToAp0);
    // Bradford adaptation takes the D65 white to the ACES white: (1,1,1)·k with k = 1 (the
    // published matrix's rows sum to 1 within 1e-15).
    for (float v : convert(t, {1, 1, 1})) EXPECT_NEAR(v, 1.0f, k_matrixTol);
}

TEST(ColorProcessors, WorkingSpaceToAcescgAndToItself) {
    const ColorConfig config = ColorConfig::builtin();
    expectMatrix(SceneLinearTransform(config, {.space = "ACEScg"}), k_rec709ToAp1);
    const double identity[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
    expectMatrix(SceneLinearTransform(config, {.space = "scene_linear"}), identity);
}

TEST(ColorProcessors, ChromaticitiesFollowTheDeliverySpace) {
    const ColorConfig config = ColorConfig::builtin();
    const auto aces = SceneLinearTransform(config).chromaticities();
    ASSERT_TRUE(aces);
    // SMPTE ST 2065-1: AP0 primaries and the ACES white.
    EXPECT_EQ(aces->red, (std::array<float, 2>{0.7347f, 0.2653f}));
    EXPECT_EQ(aces->green, (std::array<float, 2>{0.0f, 1.0f}));
    EXPECT_EQ(aces->blue, (std::array<float, 2>{0.0001f, -0.0770f}));
    EXPECT_EQ(aces->white, (std::array<float, 2>{0.32168f, 0.33767f}));
    const auto cg = SceneLinearTransform(config, {.space = "lin_ap1"}).chromaticities();
    ASSERT_TRUE(cg);
    EXPECT_EQ(cg->green, (std::array<float, 2>{0.165f, 0.830f}));
    const auto rec709 = SceneLinearTransform(config, {.space = "scene_linear"}).chromaticities();
    ASSERT_TRUE(rec709);
    EXPECT_EQ(rec709->white, (std::array<float, 2>{0.3127f, 0.3290f}));
    EXPECT_FALSE(SceneLinearTransform(config, {.space = "ACEScct"}).chromaticities())
        << "no published linear primaries for a log encoding: the attribute is left out";
}

TEST(ColorProcessors, DisplayReferredOrDataSpacesCannotHoldExrFrames) {
    EXPECT_EQ(
        errorOf([] { SceneLinearTransform(ColorConfig::builtin(), {.space = "sRGB - Display"}); }),
        "the color space 'sRGB - Display' of the OCIO built-in config cannot hold EXR frames: "
        "it is display-referred or data, and frames are scene-linear");
    EXPECT_EQ(errorOf([] { SceneLinearTransform(ColorConfig::builtin(), {.space = "raw"}); }),
              "the color space 'Raw' of the OCIO built-in config cannot hold EXR frames: "
              "it is display-referred or data, and frames are scene-linear");
}

TEST(ColorProcessors, ExposurePlusOneDoublesSceneLinear) {
    const ColorConfig config = ColorConfig::builtin();
    const SceneLinearTransform plain(config), brighter(config, {.exposureStops = 1.0});
    const std::array<float, 3> in{0.1f, 0.25f, 0.7f};
    const auto a = convert(plain, in), b = convert(brighter, in);
    // A gain of exactly 2 before a linear map: the float results differ by exactly 2 (scaling by
    // a power of two commutes with every rounding of normal numbers).
    for (std::size_t c = 0; c < 3; ++c) EXPECT_EQ(b[c], 2.0f * a[c]);
}

TEST(ColorProcessors, MidGreyThroughTheSrgbDisplay) {
    const ColorConfig config = ColorConfig::builtin();
    const DisplayTransform t(config, {.display = "sRGB - Display", .view = "Un-tone-mapped"});
    const double want = srgbEncode(0.18);  // 0.46135
    ASSERT_NEAR(want, 0.4614, 5e-5);
    // The chain is Rec.709 → AP1 → AP0 → XYZ → Rec.709 → sRGB encoding in float: the matrices
    // return 0.18 within a few ulps (1e-7 relative) and the encoding's slope at 0.18 is 1.1, so
    // 1e-5 is ample and still 1/40 of an 8-bit step.
    for (float v : convert(t, {0.18f, 0.18f, 0.18f})) EXPECT_NEAR(v, want, 1e-5);
    // Exposure (stops) before the view: 0.09 at +1 stop is 0.18.
    const DisplayTransform up(
        config, {.display = "sRGB - Display", .view = "Un-tone-mapped", .exposureStops = 1});
    for (float v : convert(up, {0.09f, 0.09f, 0.09f})) EXPECT_NEAR(v, want, 1e-5);
    // BT.1886 with black 0 and white 1 is a pure 1/2.4 power.
    const DisplayTransform video(
        config, {.display = "Rec.1886 Rec.709 - Display", .view = "Un-tone-mapped"});
    for (float v : convert(video, {0.18f, 0.18f, 0.18f}))
        EXPECT_NEAR(v, std::pow(0.18, 1 / 2.4), 1e-5);
}

TEST(ColorProcessors, AcesViewIsTheDefaultAndTonemapsGreyMonotonically) {
    const DisplayTransform t(ColorConfig::builtin());
    EXPECT_EQ(t.display(), "sRGB - Display");
    EXPECT_EQ(t.view(), "ACES 1.0 - SDR Video");
    float previous = 0;
    for (float grey : {0.01f, 0.05f, 0.18f, 0.5f, 1.0f, 4.0f, 16.0f, 100.0f, 1000.0f}) {
        const auto out = convert(t, {grey, grey, grey});
        // The RRT keeps neutrals neutral and the ODT maps the ACES white to the display's D65
        // white, so grey stays grey (within float error of the RRT's spline, 1e-5).
        EXPECT_NEAR(out[0], out[1], 1e-5) << grey;
        EXPECT_NEAR(out[2], out[1], 1e-5) << grey;
        EXPECT_GT(out[1], previous) << "monotonic in scene luminance at " << grey;
        previous = out[1];
    }
    // OCIO's builtin ODT leaves the final clip to [0, 1] out (the ACES CTL clips after encoding),
    // as in the Academy's ACES studio config that uses the same builtins: very bright scene
    // values come out a few percent above display white (1.02 at 100, measured), and the
    // PNG/TIFF writers clip. The tone scale still compresses: 1000 stays below 1.05.
    EXPECT_LT(previous, 1.05f);
    // Unlike the un-tone-mapped view, the ACES tone scale maps scene 1.0 well below white.
    EXPECT_LT(convert(t, {1, 1, 1})[1], 0.9f);
}

TEST(ColorProcessors, NonFiniteInputsBecomeFinite) {
    const ColorConfig config = ColorConfig::builtin();
    const float nan = std::numeric_limits<float>::quiet_NaN(),
                inf = std::numeric_limits<float>::infinity();
    const SceneLinearTransform exr(config);
    const DisplayTransform view(config);
    // docs/color.md: NaN is 0 and ±Inf is ±65504 before the transform.
    EXPECT_EQ(convert(exr, {nan, nan, nan}), convert(exr, {0, 0, 0}));
    EXPECT_EQ(convert(exr, {inf, 0.5f, -inf}), convert(exr, {65504, 0.5f, -65504}));
    EXPECT_EQ(convert(view, {nan, 0.18f, inf}), convert(view, {0, 0.18f, 65504}));
    for (const auto& out : {convert(exr, {inf, inf, inf}), convert(view, {inf, -inf, nan})})
        for (float v : out) EXPECT_TRUE(std::isfinite(v));
}

TEST(ColorProcessors, ImagesInAnyChannelOrderKeepAlpha) {
    const ColorConfig config = ColorConfig::builtin();
    // readExr returns channels sorted by name: A, B, G, R.
    image::Image img(2, 1, {"A", "B", "G", "R"});
    for (int x = 0; x < 2; ++x) {
        img.at(x, 0, 0) = 0.5f;   // A
        img.at(x, 0, 1) = 0.09f;  // B, premultiplied 0.18
        img.at(x, 0, 2) = 0.09f;
        img.at(x, 0, 3) = 0.09f;
    }
    image::Image forView = img;
    DisplayTransform(config, {.view = "Un-tone-mapped"}).apply(forView);
    for (int x = 0; x < 2; ++x) {
        EXPECT_EQ(forView.at(x, 0, 0), 0.5f) << "alpha is kept, straight";
        // Un-premultiplied before the view: the colour of 0.18 grey (tolerance as above).
        for (std::size_t c = 1; c < 4; ++c)
            EXPECT_NEAR(forView.at(x, 0, c), srgbEncode(0.18), 1e-5);
    }
    SceneLinearTransform(config).apply(img);
    EXPECT_EQ(img.at(0, 0, 0), 0.5f);
    for (std::size_t c = 1; c < 4; ++c) EXPECT_NEAR(img.at(1, 0, c), 0.09f, 0.09f * k_matrixTol);
    image::Image grey(1, 1, {"Y"});
    EXPECT_EQ(
        errorOf([&] { SceneLinearTransform(config).apply(grey); }),
        "converting a frame to a scene-linear space needs R, G and B channels (the image has Y)");
}

TEST(ColorProcessors, UnknownDisplayOrViewListsTheChoices) {
    EXPECT_EQ(errorOf([] { DisplayTransform(ColorConfig::builtin(), {.display = "P3"}); }),
              "the OCIO built-in config has no display 'P3' (displays: 'sRGB - Display', "
              "'Rec.1886 Rec.709 - Display')");
    EXPECT_EQ(errorOf([] { DisplayTransform(ColorConfig::builtin(), {.view = "Filmic"}); }),
              "display 'sRGB - Display' of the OCIO built-in config has no view 'Filmic' (views: "
              "'ACES 1.0 - SDR Video', 'Un-tone-mapped', 'Raw')");
    EXPECT_EQ(errorOf([] { SceneLinearTransform(ColorConfig::builtin(), {.exposureStops = NAN}); }),
              "exposure must be finite (got nan)");
}

TEST(ColorProcessors, FramesToExrAndPngCarryTheirColorSpace) {
    // The path a render takes: working space → ACES2065-1 EXR with its chromaticities, and →
    // the sRGB display for an 8-bit PNG preview.
    const ColorConfig config = ColorConfig::builtin();
    image::Image frame(4, 2, {"R", "G", "B", "A"});
    for (int y = 0; y < 2; ++y)
        for (int x = 0; x < 4; ++x)
            for (std::size_t c = 0; c < 4; ++c) frame.at(x, y, c) = c == 3 ? 1.0f : 0.18f;
    const auto dir = std::filesystem::temp_directory_path() / "dustdome-color-frames";
    image::Image exr = frame;
    const SceneLinearTransform toAces(config);
    toAces.apply(exr);
    image::ExrWriteOptions options;
    options.pixelType = image::ExrPixelType::Float;
    options.attributes.chromaticities = toAces.chromaticities();
    image::writeExr(dir / "f.exr", exr, options);
    image::ExrAttributes attributes;
    const image::Image back = image::readExr(dir / "f.exr", &attributes);
    ASSERT_TRUE(attributes.chromaticities);
    EXPECT_EQ(attributes.chromaticities->red, (std::array<float, 2>{0.7347f, 0.2653f}));
    // Grey stays grey in ACES2065-1 (Bradford maps D65 to the ACES white): 0.18 within the
    // matrix tolerance above.
    EXPECT_NEAR(back.at(0, 0, *back.channelIndex("G")), 0.18f, 0.18f * k_matrixTol);

    image::Image preview = frame;
    DisplayTransform(config, {.view = "Un-tone-mapped"}).apply(preview);
    image::writePng(dir / "f.png", preview);
    const image::Image png = image::readPng(dir / "f.png");
    // 0.46135 · 255 = 117.6: the nearest 8-bit code is 118.
    EXPECT_EQ(std::lround(png.at(3, 1, 1) * 255.0f), 118);
    EXPECT_EQ(png.at(3, 1, 3), 1.0f);
    std::filesystem::remove_all(dir);
}
