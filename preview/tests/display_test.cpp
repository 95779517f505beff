// OCIO's GPU shader in the preview's display pass against color::DisplayTransform on the CPU
// (the batch PNG previews), on a headless context: ramps over six decades, straight and
// premultiplied alpha, exposure, and non-finite values (STYLE.md: GPU against CPU with explicit
// tolerances, NaN and Inf included).
#include "dustdome/preview/display.h"
#include "dustdome/color/processors.h"
#include "dustdome/gl/context.h"
#include "dustdome/testing/error_of.h"

#include <gtest/gtest.h>

#include <cctype>
#include <cmath>
#include <limits>

namespace dustdome::preview {
namespace {

// A 64 x 4 RGBA test frame (premultiplied): row 0 a log ramp 1e-4 .. 1e2 in grey and colours,
// row 1 the same at alpha 0.5, row 2 alpha 0 (outside the dome circle), row 3 special values.
image::Image testFrame() {
    constexpr int w = 64;
    image::Image img(w, 4, {"R", "G", "B", "A"});
    const float inf = std::numeric_limits<float>::infinity(),
                nan = std::numeric_limits<float>::quiet_NaN();
    for (int x = 0; x < w; ++x) {
        const float v = float(std::pow(10.0, -4.0 + 6.0 * x / (w - 1)));
        const float rgb[3] = {v, v * (x % 3 == 0 ? 1.0f : 0.3f), v * (x % 2 == 0 ? 1.0f : 0.1f)};
        for (std::size_t c = 0; c < 3; ++c) {
            img.at(x, 0, c) = rgb[c];
            img.at(x, 1, c) = 0.5f * rgb[c];
            img.at(x, 2, c) = 0.0f;
        }
        img.at(x, 0, 3) = 1.0f;
        img.at(x, 1, 3) = 0.5f;
        img.at(x, 2, 3) = 0.0f;
        // Finite values beyond the half-float range (1e30) are left out: there OCIO's CPU ACES
        // output transform gives black and its GPU shader white; frames never hold them
        // (non-finite values become +-65504, processors.h).
        const float special[8] = {nan, inf, -inf, -0.5f, 1e4f, 65504.0f, 0.0f, 1.0f};
        for (std::size_t c = 0; c < 3; ++c) img.at(x, 3, c) = special[std::size_t(x + int(c)) % 8];
        img.at(x, 3, 3) = x % 5 == 0 ? nan : 1.0f;
    }
    return img;
}

// The display pass's 8-bit output for `frame`, drawn 1:1 into an offscreen framebuffer.
image::Image gpuDisplay(const image::Image& frame, const DisplayPass& pass, double exposure) {
    GLuint tex = 0, target = 0, fbo = 0;
    glCreateTextures(GL_TEXTURE_2D, 1, &tex);
    glTextureStorage2D(tex, 1, GL_RGBA32F, frame.width, frame.height);
    glTextureSubImage2D(tex, 0, 0, 0, frame.width, frame.height, GL_RGBA, GL_FLOAT,
                        frame.pixels.data());
    glTextureParameteri(tex, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTextureParameteri(tex, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    glCreateTextures(GL_TEXTURE_2D, 1, &target);
    glTextureStorage2D(target, 1, GL_RGBA8, frame.width, frame.height);
    glCreateFramebuffers(1, &fbo);
    glNamedFramebufferTexture(fbo, GL_COLOR_ATTACHMENT0, target, 0);
    glBindFramebuffer(GL_FRAMEBUFFER, fbo);
    pass.draw(tex, 0, 0, frame.width, frame.height, exposure);
    std::vector<unsigned char> rgba(std::size_t(frame.width) * std::size_t(frame.height) * 4);
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glReadPixels(0, 0, frame.width, frame.height, GL_RGBA, GL_UNSIGNED_BYTE, rgba.data());
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    glDeleteFramebuffers(1, &fbo);
    glDeleteTextures(1, &target);
    glDeleteTextures(1, &tex);
    image::Image out(frame.width, frame.height, {"R", "G", "B"});
    for (int y = 0; y < frame.height; ++y)  // the display pass puts row 0 at the top
        for (int x = 0; x < frame.width; ++x)
            for (std::size_t c = 0; c < 3; ++c)
                out.at(x, y, c) =
                    float(rgba[(std::size_t(frame.height - 1 - y) * std::size_t(frame.width) +
                                std::size_t(x)) *
                                   4 +
                               c]);
    return out;
}

class DisplayPassTest
    : public ::testing::TestWithParam<std::tuple<std::string, std::string, double>> {
protected:
    void SetUp() override { m_context = gl::HeadlessContext::create(); }
    std::unique_ptr<gl::HeadlessContext> m_context;
};

TEST_P(DisplayPassTest, MatchesTheCpuDisplayTransformWithinOneCodeValue) {
    const auto [display, view, exposure] = GetParam();
    const color::ColorConfig config = color::ColorConfig::builtin();
    color::DisplayOptions o;
    o.display = display;
    o.view = view;
    const DisplayPass pass(previewShaderLibrary(), config, o);
    const image::Image frame = testFrame();
    const image::Image gpu = gpuDisplay(frame, pass, exposure);

    image::Image cpu = frame;
    o.exposureStops = exposure;
    color::DisplayTransform(config, o).apply(cpu);
    // Both are float math of the same ops; the GPU output is rounded to 8 bits by the
    // framebuffer, so the CPU value rounded to 8 bits may differ by one code value where it
    // lies near a rounding boundary, never more.
    int worst = 0, differing = 0;
    for (int y = 0; y < frame.height; ++y)
        for (int x = 0; x < frame.width; ++x)
            for (std::size_t c = 0; c < 3; ++c) {
                const float expected = std::round(std::clamp(cpu.at(x, y, c), 0.0f, 1.0f) * 255.0f);
                const int d = int(std::abs(gpu.at(x, y, c) - expected));
                worst = std::max(worst, d);
                differing += d > 0;
                EXPECT_LE(d, 1) << "pixel " << x << "," << y << " channel " << c << ": GPU "
                                << gpu.at(x, y, c) << ", CPU " << cpu.at(x, y, c) * 255.0f;
            }
    // Off-by-one only near boundaries: a small fraction of the 768 values.
    EXPECT_LT(differing, 40) << "worst " << worst;
}

INSTANTIATE_TEST_SUITE_P(
    BuiltinConfig, DisplayPassTest,
    ::testing::Values(
        std::tuple(std::string("sRGB - Display"), std::string("ACES 1.0 - SDR Video"), 0.0),
        std::tuple(std::string("sRGB - Display"), std::string("ACES 1.0 - SDR Video"), 2.5),
        std::tuple(std::string("sRGB - Display"), std::string("Un-tone-mapped"), -1.0),
        std::tuple(std::string("Rec.1886 Rec.709 - Display"), std::string("ACES 1.0 - SDR Video"),
                   0.0),
        std::tuple(std::string("sRGB - Display"), std::string("Raw"), 0.0)),
    [](const ::testing::TestParamInfo<DisplayPassTest::ParamType>& p) {
        // "sRGB_Display_ACES_1_0_SDR_Video_exposure_2_5": letters and digits only, as gtest wants.
        std::string name = std::string(std::get<0>(p.param)) + "_" + std::get<1>(p.param) +
                           "_exposure_" + std::to_string(std::get<2>(p.param)).substr(0, 4);
        std::string out;
        for (char c : name) {
            const bool keep = std::isalnum(static_cast<unsigned char>(c)) != 0;
            if (keep)
                out += c;
            else if (!out.empty() && out.back() != '_')
                out += '_';
        }
        return out;
    });

TEST(DisplayPass, AnUnknownViewIsTheBatchRenderersError) {
    const auto context = gl::HeadlessContext::create();
    color::DisplayOptions o;
    o.view = "Filmic";
    EXPECT_EQ(testing::errorOf(
                  [&] { DisplayPass(previewShaderLibrary(), color::ColorConfig::builtin(), o); }),
              "display 'sRGB - Display' of the OCIO built-in config has no view 'Filmic' (views: "
              "'ACES 1.0 - SDR Video', 'Un-tone-mapped', 'Raw')");
}

}  // namespace
}  // namespace dustdome::preview
