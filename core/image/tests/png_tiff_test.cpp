#include "dustdome/base/error.h"
#include "dustdome/image/jpeg.h"
#include "dustdome/image/png.h"
#include "dustdome/image/tiff.h"

#include "dustdome/testing/error_of.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>

using namespace dustdome;
using namespace dustdome::image;
namespace fs = std::filesystem;

namespace {
using dustdome::testing::errorOf;

fs::path scratch(const std::string& name) {
    const fs::path dir =
        fs::temp_directory_path() / ("dustdome-png-tiff-" + std::to_string(::getpid()));
    fs::create_directories(dir);
    return dir / name;
}

// A gradient through every channel, with values outside [0, 1] and NaN in the first row.
Image testImage(std::vector<std::string> channels) {
    Image img(37, 11, std::move(channels));
    for (int y = 0; y < img.height; ++y)
        for (int x = 0; x < img.width; ++x)
            for (std::size_t c = 0; c < img.channelCount(); ++c)
                img.at(x, y, c) = float(x * 7 + y * 13 + int(c) * 5 % 97) / 500.0f;
    img.at(0, 0, 0) = -0.25f;
    img.at(1, 0, 0) = 1.75f;
    img.at(2, 0, 0) = std::numeric_limits<float>::quiet_NaN();
    img.at(3, 0, 0) = std::numeric_limits<float>::infinity();
    return img;
}

// What a stored sample must read back as: clamped to [0, 1] (NaN as 0), within half a step.
float expected(float v) {
    return std::isnan(v) ? 0.0f : std::clamp(v, 0.0f, 1.0f);
}

void expectRoundTrip(const Image& written, const Image& read, int bitDepth) {
    ASSERT_EQ(read.width, written.width);
    ASSERT_EQ(read.height, written.height);
    ASSERT_EQ(read.channels, written.channels);
    // Rounding to the nearest of 2^b − 1 steps errs by at most half a step (plus float error);
    // 8-bit colour is dithered first (TPDF, within ±1 step), so it errs by at most 1.5 steps.
    const float step = 1.0f / float((1 << bitDepth) - 1);
    for (int y = 0; y < read.height; ++y)
        for (int x = 0; x < read.width; ++x)
            for (std::size_t c = 0; c < read.channelCount(); ++c) {
                const bool dithered = bitDepth == 8 && read.channels[c] != "A";
                ASSERT_NEAR(read.at(x, y, c), expected(written.at(x, y, c)),
                            (dithered ? 1.5f : 0.5f) * step + 1e-7f)
                    << x << "," << y << "," << c;
            }
}

// A smooth dark gradient along x, the same in every row and channel: 0.02 to 0.10 of display
// white over 1400 pixels (issue 22's banding case: 20 code values in 8 bits).
Image darkGradient() {
    Image img(1400, 64, {"R", "G", "B"});
    for (int y = 0; y < img.height; ++y)
        for (int x = 0; x < img.width; ++x)
            for (std::size_t c = 0; c < 3; ++c)
                img.at(x, y, c) = 0.02f + 0.08f * float(x) / float(img.width - 1);
    return img;
}

// The largest |mean(read) − mean(written)| over 16 × 16 windows and channels, in 8-bit steps.
double worstWindowError(const Image& written, const Image& read) {
    double worst = 0;
    for (int y0 = 0; y0 + 16 <= read.height; y0 += 16)
        for (int x0 = 0; x0 + 16 <= read.width; x0 += 16)
            for (std::size_t c = 0; c < 3; ++c) {
                double sum = 0;
                for (int y = y0; y < y0 + 16; ++y)
                    for (int x = x0; x < x0 + 16; ++x)
                        sum += double(read.at(x, y, c)) - double(written.at(x, y, c));
                worst = std::max(worst, std::abs(sum / 256.0) * 255.0);
            }
    return worst;
}

std::string bytesOf(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// Built with snprintf: GCC 12 warns falsely (-Wrestrict) on chains of std::string operator+.
std::string fileName(int bits, std::size_t channels, const char* ext) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "t%d-%zu%s", bits, channels, ext);
    return buf;
}

bool onlyFinalFileIn(const fs::path& dir) {
    int n = 0;
    for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir)) ++n;
    return n == 1;
}
}  // namespace

TEST(Png, RoundTripsEightAndSixteenBitsInEveryLayout) {
    for (int bits : {8, 16})
        for (const auto& channels : std::vector<std::vector<std::string>>{
                 {"R", "G", "B", "A"}, {"R", "G", "B"}, {"Y"}, {"Y", "A"}}) {
            const Image img = testImage(channels);
            const fs::path file = scratch(fileName(bits, channels.size(), ".png"));
            writePng(
                file, img,
                {.bitDepth = bits, .text = {{"dustdome:frame", "12"}, {"Software", "dustdome"}}});
            PngInfo info;
            const Image back = readPng(file, &info);
            EXPECT_EQ(info.bitDepth, bits);
            EXPECT_EQ(info.text.at("dustdome:frame"), "12");
            expectRoundTrip(img, back, bits);
            // The header as the PNG specification lays it out (§11.2.2): bit depth at byte 24,
            // colour type at 25 (0 grey, 2 RGB, 4 grey+alpha, 6 RGBA).
            const std::string bytes = bytesOf(file);
            ASSERT_GT(bytes.size(), 26u);
            EXPECT_EQ(bytes.substr(1, 3), "PNG");
            EXPECT_EQ(int(bytes[24]), bits);
            const int colorType = channels.size() >= 3 ? (channels.size() == 4 ? 6 : 2)
                                                       : (channels.size() == 2 ? 4 : 0);
            EXPECT_EQ(int(bytes[25]), colorType);
        }
}

TEST(Png, EightBitDitherHasNoBandingSteps) {
    // Issue 22: 8-bit PNGs banded. With TPDF dither (Lipshitz, Wannamaker & Vanderkooy 1992)
    // each sample's error is e = q − v with mean 0 and variance 1/12 + 1/6 = 1/4 step² whatever
    // the signal (rounding's 1/12 plus the triangle's 1/6), so:
    //  - a 16 × 16 window's mean error has std ½/16 step; 1044 windows stay within 5 std, 0.16;
    //  - the variance over all 268,800 samples is 1/4 within 0.005 (its std is ≈ 0.0007 for
    //    this bounded error; undithered rounding gives 1/12, RPDF dither 1/6);
    //  - no sample errs by more than 1.5 steps (|dither| < 1, plus rounding's ½).
    const Image img = darkGradient();
    const fs::path file = scratch("gradient.png");
    writePng(file, img);
    const Image back = readPng(file);
    EXPECT_LT(worstWindowError(img, back), 0.16);
    double sum = 0, sum2 = 0, worst = 0;
    for (std::size_t i = 0; i < img.pixels.size(); ++i) {
        const double e = (double(back.pixels[i]) - double(img.pixels[i])) * 255.0;
        sum += e;
        sum2 += e * e;
        worst = std::max(worst, std::abs(e));
    }
    const double n = double(img.pixels.size());
    EXPECT_NEAR(sum / n, 0.0, 0.005) << "the mean is kept (std 0.001)";
    EXPECT_NEAR(sum2 / n - (sum / n) * (sum / n), 0.25, 0.005) << "TPDF's total error power";
    EXPECT_LE(worst, 1.5 + 1e-3);

    // The test sees banding: rounding alone misses the window means by up to ½ step (the
    // gradient rises 0.23 step over a window, so its mean error comes within 0.12 of ½).
    writePng(file, img, {.dither = false});
    EXPECT_GT(worstWindowError(img, readPng(file)), 0.35);

    // Deterministic per pixel: the same image gives the same bytes (a still does not shimmer).
    writePng(file, img);
    const std::string first = bytesOf(file);
    writePng(scratch("gradient-again.png"), img);
    EXPECT_EQ(bytesOf(scratch("gradient-again.png")), first);
    // The dither is per pixel and channel, not a pattern shared by all three channels.
    int differentChannels = 0;
    for (int x = 0; x < back.width; ++x)
        differentChannels += back.at(x, 7, 0) != back.at(x, 7, 1);
    EXPECT_GT(differentChannels, back.width / 4);
}

TEST(Png, DitherKeepsBlackWhiteAndAlphaExact) {
    // Black outside the dome, clipped white and alpha are stored exactly; 16 bits undithered.
    Image img(64, 64, {"R", "G", "B", "A"});
    for (int y = 0; y < 64; ++y)
        for (int x = 0; x < 64; ++x) {
            const float v = x < 32 ? 0.0f : 1.0f;
            for (std::size_t c = 0; c < 3; ++c) img.at(x, y, c) = v;
            img.at(x, y, 3) = float(y) / 63.0f;
        }
    writePng(scratch("rails.png"), img);
    const Image back = readPng(scratch("rails.png"));
    for (int y = 0; y < 64; ++y)
        for (int x = 0; x < 64; ++x) {
            for (std::size_t c = 0; c < 3; ++c) ASSERT_EQ(back.at(x, y, c), x < 32 ? 0.0f : 1.0f);
            ASSERT_NEAR(back.at(x, y, 3), float(y) / 63.0f, 0.5f / 255.0f + 1e-7f);
        }
    const Image gradient = darkGradient();
    writePng(scratch("gradient16.png"), gradient, {.bitDepth = 16});
    const Image back16 = readPng(scratch("gradient16.png"));
    for (std::size_t i = 0; i < gradient.pixels.size(); ++i)
        ASSERT_NEAR(back16.pixels[i], gradient.pixels[i], 0.5f / 65535.0f + 1e-7f);
}

TEST(Tiff, EightBitsAreDitheredAsPngs) {
    const Image img = darkGradient();
    writeTiff(scratch("gradient.tif"), img, {.bitDepth = 8});
    EXPECT_LT(worstWindowError(img, readTiff(scratch("gradient.tif"))), 0.16);
    writePng(scratch("gradient-tiff.png"), img);
    EXPECT_EQ(readTiff(scratch("gradient.tif")).pixels, readPng(scratch("gradient-tiff.png")).pixels)
        << "one quantizer";
}

TEST(Png, ChannelsAreFoundByNameAsReadExrOrdersThem) {
    Image img(2, 1, {"A", "B", "G", "R"});
    img.at(0, 0, 0) = 1.0f, img.at(0, 0, 1) = 0.0f, img.at(0, 0, 2) = 0.0f, img.at(0, 0, 3) = 1.0f;
    const fs::path file = scratch("order.png");
    writePng(file, img);
    const Image back = readPng(file);
    ASSERT_EQ(back.channels, (std::vector<std::string>{"R", "G", "B", "A"}));
    EXPECT_EQ(back.at(0, 0, 0), 1.0f) << "red stays red";
    EXPECT_EQ(back.at(0, 0, 2), 0.0f);
}

TEST(Png, ErrorsNameTheFileAndProblem) {
    const fs::path file = scratch("bad.png");
    EXPECT_EQ(errorOf([&] {
                  writePng(file, testImage({"R", "G", "B"}), {.bitDepth = 12});
              }),
              "cannot write PNG '" + file.string() + "': bit depth must be 8 or 16 (got 12)");
    EXPECT_EQ(
        errorOf([&] { writePng(file, testImage({"X"})); }),
        "cannot write PNG '" + file.string() + "': it needs channels R,G,B or Y (the image has X)");
    EXPECT_EQ(errorOf([&] { readPng(scratch("missing.png")); }),
              "cannot read PNG '" + scratch("missing.png").string() + "': no such file");
    std::ofstream(scratch("fake.png")) << "not a png at all";
    EXPECT_EQ(errorOf([&] { readPng(scratch("fake.png")); }),
              "cannot read PNG '" + scratch("fake.png").string() + "': not a PNG file");
    // A truncated file: libpng's own message, after the file name.
    const fs::path good = scratch("good.png");
    writePng(good, testImage({"R", "G", "B"}));
    const std::string bytes = bytesOf(good);
    std::ofstream(scratch("truncated.png"), std::ios::binary) << bytes.substr(0, bytes.size() / 2);
    const std::string msg = errorOf([&] { readPng(scratch("truncated.png")); });
    EXPECT_EQ(msg.rfind("cannot read PNG '" + scratch("truncated.png").string() + "': ", 0), 0u)
        << msg;
    EXPECT_GT(msg.size(), ("cannot read PNG '" + scratch("truncated.png").string() + "': ").size())
        << msg;
}

TEST(Png, WritingIsAtomic) {
    const fs::path dir = scratch("atomic");
    fs::remove_all(dir);
    const fs::path file = dir / "frame.0001.png";
    writePng(file, testImage({"R", "G", "B", "A"}));
    writePng(file, testImage({"Y"}));  // replaces it whole
    EXPECT_TRUE(onlyFinalFileIn(dir)) << "no temporary file left behind";
    EXPECT_EQ(readPng(file).channels, (std::vector<std::string>{"Y"}));
}

TEST(Tiff, RoundTripsEightAndSixteenBits) {
    for (int bits : {8, 16})
        for (auto compression :
             {TiffCompression::None, TiffCompression::Deflate, TiffCompression::Lzw})
            for (const auto& channels :
                 std::vector<std::vector<std::string>>{{"R", "G", "B", "A"}, {"Y"}}) {
                const Image img = testImage(channels);
                const fs::path file = scratch(fileName(bits, channels.size(), ".tif"));
                writeTiff(file, img,
                          {.bitDepth = bits, .compression = compression, .description = "frame 7"});
                TiffInfo info;
                const Image back = readTiff(file, &info);
                EXPECT_EQ(info.bitDepth, bits);
                EXPECT_EQ(info.description, "frame 7");
                expectRoundTrip(img, back, bits);
            }
}

TEST(Tiff, ErrorsAndAtomicity) {
    const fs::path dir = scratch("tiff-atomic");
    fs::remove_all(dir);
    const fs::path file = dir / "frame.tif";
    EXPECT_EQ(errorOf([&] {
                  writeTiff(file, testImage({"R", "G", "B"}), {.bitDepth = 32});
              }),
              "cannot write TIFF '" + file.string() + "': bit depth must be 8 or 16 (got 32)");
    EXPECT_EQ(errorOf([&] { writeTiff(file, Image(0, 4, {"Y"})); }),
              "cannot write TIFF '" + file.string() + "': the image is empty (0x4)");
    writeTiff(file, testImage({"R", "G", "B"}));
    EXPECT_TRUE(onlyFinalFileIn(dir));
    EXPECT_EQ(errorOf([&] { readTiff(dir / "none.tif"); }),
              "cannot read TIFF '" + (dir / "none.tif").string() + "': no such file");
    std::ofstream(dir / "fake.tif") << "II*\0garbage";
    const std::string msg = errorOf([&] { readTiff(dir / "fake.tif"); });
    EXPECT_EQ(msg.rfind("cannot read TIFF '" + (dir / "fake.tif").string() + "': ", 0), 0u) << msg;
}

TEST(Jpeg, RoundTripsADarkGradientWithItsComment) {
    // 4:4:4 at quality 95: libjpeg scales the luminance DC step of 16 (ITU T.81 Table K.1) by
    // (200 − 2·95)% to 2 (1.6 rounded), i.e. 2/8 = 0.25 of a step in a block's mean, so an 8 × 8
    // block's mean errs by at most 1/8 step from its DC, plus the dither's mean over 64
    // samples (std ½/8, 5 std 0.31) and the colour conversion's rounding (the channels are
    // equal: Cb = Cr = 128 exactly, Y rounds within ½). Per pixel the AC quantization errs more.
    const Image img = darkGradient();
    const fs::path file = scratch("gradient.jpg");
    std::string comment(70000, 'x');  // past one COM marker's 65,533 bytes
    comment += "{\"dustdome:frame\": \"12\"}";
    writeJpeg(file, img, {.comment = comment});
    JpegInfo info;
    const Image back = readJpeg(file, &info);
    ASSERT_EQ(back.channels, (std::vector<std::string>{"R", "G", "B"}));
    ASSERT_EQ(back.width, img.width);
    ASSERT_EQ(back.height, img.height);
    EXPECT_EQ(info.comment, comment);
    double worstBlock = 0, worstPixel = 0;
    for (int y0 = 0; y0 < img.height; y0 += 8)
        for (int x0 = 0; x0 + 8 <= img.width; x0 += 8) {
            double sum = 0;
            for (int y = y0; y < y0 + 8; ++y)
                for (int x = x0; x < x0 + 8; ++x) {
                    const double e = (double(back.at(x, y, 1)) - double(img.at(x, y, 1))) * 255.0;
                    sum += e;
                    worstPixel = std::max(worstPixel, std::abs(e));
                }
            worstBlock = std::max(worstBlock, std::abs(sum / 64.0));
        }
    EXPECT_LT(worstBlock, 0.125 + 0.31 + 0.5);
    EXPECT_LT(worstPixel, 4.0);
    // Opaque: an A channel is dropped; grey images stay grey.
    Image rgba(16, 8, {"R", "G", "B", "A"});
    writeJpeg(scratch("rgba.jpg"), rgba);
    EXPECT_EQ(readJpeg(scratch("rgba.jpg")).channels, (std::vector<std::string>{"R", "G", "B"}));
    writeJpeg(scratch("grey.jpg"), testImage({"Y"}));
    EXPECT_EQ(readJpeg(scratch("grey.jpg")).channels, (std::vector<std::string>{"Y"}));
}

TEST(Jpeg, ErrorsNameTheFileAndAtomicity) {
    const fs::path dir = scratch("jpeg-atomic");
    fs::remove_all(dir);
    const fs::path file = dir / "frame.jpg";
    EXPECT_EQ(errorOf([&] { writeJpeg(file, testImage({"R", "G", "B"}), {.quality = 0}); }),
              "cannot write JPEG '" + file.string() + "': quality must be between 1 and 100 (got 0)");
    EXPECT_EQ(errorOf([&] { writeJpeg(file, testImage({"X"})); }),
              "cannot write JPEG '" + file.string() + "': it needs channels R,G,B or Y (the image has X)");
    writeJpeg(file, testImage({"R", "G", "B"}));
    writeJpeg(file, testImage({"R", "G", "B"}));
    EXPECT_TRUE(onlyFinalFileIn(dir));
    EXPECT_EQ(errorOf([&] { readJpeg(dir / "none.jpg"); }),
              "cannot read JPEG '" + (dir / "none.jpg").string() + "': no such file");
    std::ofstream(dir / "fake.jpg") << "not a jpeg";
    const std::string msg = errorOf([&] { readJpeg(dir / "fake.jpg"); });
    EXPECT_EQ(msg.rfind("cannot read JPEG '" + (dir / "fake.jpg").string() + "': ", 0), 0u) << msg;
    EXPECT_GT(msg.size(), ("cannot read JPEG '" + (dir / "fake.jpg").string() + "': ").size());
}
