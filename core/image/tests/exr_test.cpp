#include "dustdome/base/error.h"
#include "dustdome/image/exr.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <string>

namespace fs = std::filesystem;
using namespace dustdome;
using namespace dustdome::image;

namespace {
class ExrTest : public ::testing::Test {
protected:
    void SetUp() override {
        dir = fs::temp_directory_path() /
              (std::string("dustdome-exr-") +
               ::testing::UnitTest::GetInstance()->current_test_info()->name());
        fs::remove_all(dir);
        fs::create_directories(dir);
    }
    void TearDown() override { fs::remove_all(dir); }
    fs::path dir;
};

Image gradient(int w, int h, std::vector<std::string> channels) {
    Image img(w, h, std::move(channels));
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            for (std::size_t c = 0; c < img.channelCount(); ++c)
                img.at(x, y, c) = float(x) / float(w) + 10.0f * float(y) / float(h) + float(c) * 0.25f;
    return img;
}

std::string run(const std::string& cmd) {
    std::string out;
    std::unique_ptr<FILE, int (*)(FILE*)> p(popen((cmd + " 2>&1").c_str(), "r"), pclose);
    if (!p) return out;
    char buf[4096];
    while (std::size_t n = std::fread(buf, 1, sizeof buf, p.get())) out.append(buf, n);
    return out;
}
}  // namespace

TEST_F(ExrTest, FloatRoundTripIsExact) {
    const Image img = gradient(37, 23, {"R", "G", "B", "A"});
    const fs::path file = dir / "float.exr";
    writeExr(file, img, {.pixelType = ExrPixelType::Float});
    const Image back = readExr(file);
    ASSERT_EQ(back.width, 37);
    ASSERT_EQ(back.height, 23);
    // EXR stores channels sorted by name.
    ASSERT_EQ(back.channels, (std::vector<std::string>{"A", "B", "G", "R"}));
    for (int y = 0; y < img.height; ++y)
        for (int x = 0; x < img.width; ++x)
            for (const char* name : {"R", "G", "B", "A"})
                ASSERT_EQ(back.at(x, y, *back.channelIndex(name)), img.at(x, y, *img.channelIndex(name)));
}

TEST_F(ExrTest, HalfRoundTripIsWithinHalfPrecision) {
    const Image img = gradient(16, 16, {"R", "G", "B", "A"});
    const fs::path file = dir / "half.exr";
    writeExr(file, img);  // half, ZIP by default
    const Image back = readExr(file);
    for (int y = 0; y < img.height; ++y)
        for (int x = 0; x < img.width; ++x)
            for (const char* name : {"R", "G", "B", "A"}) {
                const float v = img.at(x, y, *img.channelIndex(name));
                // A half has an 11-bit significand: relative rounding error at most 2^-11.
                EXPECT_NEAR(back.at(x, y, *back.channelIndex(name)), v, std::abs(v) * 0x1p-11f + 1e-7f);
            }
}

TEST_F(ExrTest, HalfOutputHoldsNoInfinityOrNaN) {
    // Issue 20: delivered half EXRs held Inf at the stars: values above 65504 round to Inf in a
    // half. They are clamped to ±65504, NaN becomes 0, and the count is returned and recorded.
    Image img(24, 1, {"Y"});  // one channel: EXR files list channels in name order
    const float values[] = {1e6f, -1e6f, std::nanf(""), 65504.0f, 65519.0f, 70000.0f, 1.0f, -3.0f,
                            std::numeric_limits<float>::infinity(), 0.5f, 2.0f, 4.0f,
                            60000.0f, 1e-3f, 0.0f, 7.0f, 8.0f, 9.0f, 10.0f, 11.0f, 12.0f, 13.0f, 14.0f, 15.0f};
    std::copy(std::begin(values), std::end(values), img.pixels.begin());
    ExrWriteOptions opt;
    opt.clampedCountAttribute = "clamped";
    const fs::path file = dir / "bright.exr";
    // 1e6, -1e6, NaN, 65519 (rounds to Inf in a half), 70000, Inf: six.
    EXPECT_EQ(writeExr(file, img, opt), 6u);
    ExrAttributes attrs;
    const Image back = readExr(file, &attrs);
    EXPECT_EQ(attrs.ints.at("clamped"), 6);
    for (std::size_t i = 0; i < back.pixels.size(); ++i) EXPECT_TRUE(std::isfinite(back.pixels[i])) << i;
    EXPECT_EQ(back.pixels[0], 65504.0f);
    EXPECT_EQ(back.pixels[1], -65504.0f);
    EXPECT_EQ(back.pixels[2], 0.0f);
    EXPECT_EQ(back.pixels[3], 65504.0f);  // the largest half itself is kept
    EXPECT_EQ(back.pixels[8], 65504.0f);
    EXPECT_EQ(back.pixels[12], 60000.0f);  // a half holds 60000 exactly
    // Float output is written as it is, and nothing is counted.
    opt.pixelType = ExrPixelType::Float;
    EXPECT_EQ(writeExr(dir / "bright_float.exr", img, opt), 0u);
    EXPECT_EQ(readExr(dir / "bright_float.exr").pixels[0], 1e6f);
}

TEST_F(ExrTest, SingleChannelFloatAndAttributes) {
    Image img = gradient(72, 10, {"Y"});
    ExrWriteOptions opt;
    opt.pixelType = ExrPixelType::Float;
    opt.attributes.floats["albedo"] = 0.6f;
    opt.attributes.ints["photons"] = 1000000;
    opt.attributes.strings["show"] = "Fly-around";
    opt.attributes.chromaticities = Chromaticities{{0.7347f, 0.2653f}, {0.0f, 1.0f}, {0.0001f, -0.077f}, {0.32168f, 0.33767f}};
    const fs::path file = dir / "table.exr";
    writeExr(file, img, opt);
    ExrAttributes attrs;
    const Image back = readExr(file, &attrs);
    EXPECT_EQ(back.channels, std::vector<std::string>{"Y"});
    EXPECT_EQ(back.pixels, img.pixels);
    EXPECT_EQ(attrs.floats.at("albedo"), 0.6f);
    EXPECT_EQ(attrs.ints.at("photons"), 1000000);
    EXPECT_EQ(attrs.strings.at("show"), "Fly-around");
    ASSERT_TRUE(attrs.chromaticities);
    EXPECT_FLOAT_EQ(attrs.chromaticities->white[0], 0.32168f);
}

TEST_F(ExrTest, EveryCompressionRoundTrips) {
    const Image img = gradient(64, 48, {"R", "G", "B"});
    for (const char* name : {"none", "zip", "zips", "piz", "dwaa", "dwab"}) {
        const ExrCompression c = parseExrCompression(name);
        EXPECT_STREQ(exrCompressionName(c), name);
        const fs::path file = dir / (std::string(name) + ".exr");
        writeExr(file, img, {.pixelType = ExrPixelType::Half, .compression = c});
        const Image back = readExr(file);
        double se = 0;
        for (int y = 0; y < img.height; ++y)
            for (int x = 0; x < img.width; ++x)
                for (const char* ch : {"R", "G", "B"}) {
                    const double d = back.at(x, y, *back.channelIndex(ch)) - img.at(x, y, *img.channelIndex(ch));
                    se += d * d;
                }
        const double rms = std::sqrt(se / double(img.pixels.size()));
        const bool lossy = c == ExrCompression::Dwaa || c == ExrCompression::Dwab;
        // Lossless codecs keep the half values (rounding 2^-11 relative, values below 11.75);
        // DWA is lossy by design and is only held to 1% of the range on a smooth image.
        EXPECT_LT(rms, lossy ? 0.1175 : 11.75 * 0x1p-11) << name;
    }
    EXPECT_THROW(parseExrCompression("lzw"), Error);
}

TEST_F(ExrTest, WritingLeavesNoTemporaryFiles) {
    writeExr(dir / "a.exr", gradient(8, 8, {"R", "G", "B", "A"}));
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename());
    EXPECT_EQ(names, std::vector<std::string>{"a.exr"});
}

TEST_F(ExrTest, TruncatedAndMissingFilesAreErrorsNamingTheFile) {
    const fs::path file = dir / "frame.exr";
    writeExr(file, gradient(256, 256, {"R", "G", "B", "A"}), {.compression = ExrCompression::None});
    const auto size = fs::file_size(file);
    fs::resize_file(file, size / 2);
    try {
        readExr(file);
        FAIL() << "a truncated EXR must not read";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("frame.exr"), std::string::npos) << e.what();
    }
    try {
        readExr(dir / "nope.exr");
        FAIL();
    } catch (const Error& e) {
        EXPECT_EQ(std::string(e.what()), "cannot read EXR '" + (dir / "nope.exr").string() + "': no such file");
    }
    std::ofstream(dir / "text.exr") << "not an image";
    EXPECT_THROW(readExr(dir / "text.exr"), Error);
}

TEST_F(ExrTest, EmptyImageIsRefused) {
    EXPECT_THROW(writeExr(dir / "empty.exr", Image(0, 0, {"R"})), Error);
    EXPECT_FALSE(fs::exists(dir / "empty.exr"));
}

// An independent reader (exrheader, from Debian's openexr package) sees what we wrote.
TEST_F(ExrTest, ExrheaderReadsOurAttributes) {
    ExrWriteOptions opt;
    opt.compression = ExrCompression::Piz;
    opt.attributes.floats["tau_max"] = 10.0f;
    opt.attributes.strings["dustdome:show"] = "Cocoon";
    const fs::path file = dir / "independent.exr";
    writeExr(file, gradient(20, 10, {"R", "G", "B", "A"}), opt);
    const std::string out = run("exrheader '" + file.string() + "'");
    EXPECT_NE(out.find("tau_max (type float): 10"), std::string::npos) << out;
    EXPECT_NE(out.find("dustdome:show (type string): \"Cocoon\""), std::string::npos) << out;
    EXPECT_NE(out.find("piz"), std::string::npos) << out;
    EXPECT_NE(out.find("R, 16-bit floating-point"), std::string::npos) << out;
    EXPECT_NE(out.find("(0 0) - (19 9)"), std::string::npos) << out;
}
