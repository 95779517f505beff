#pragma once
// OpenEXR I/O for frames, tables and test images. Writing is atomic (a temporary file, then a
// rename), so a killed render never leaves a truncated frame under its final name.
#include "dustdome/base/generation.h"

#include <array>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace dustdome::image {

// A float image with named channels, interleaved, row-major, top row first.
struct Image {
    int width = 0;
    int height = 0;
    std::vector<std::string> channels;  // e.g. {"R","G","B","A"} or {"Y"}
    std::vector<float> pixels;          // width * height * channels.size()
    // A number no other image of the process has had (base/generation.h), new at every copy:
    // the GPU keys its upload of a background by it (GpuRenderer). Code that changes the pixels
    // of an image already rendered from calls generation.bump().
    Generation generation;

    Image() = default;
    Image(int w, int h, std::vector<std::string> names);

    std::size_t channelCount() const { return channels.size(); }
    float& at(int x, int y, std::size_t c) { return pixels[index(x, y, c)]; }
    float at(int x, int y, std::size_t c) const { return pixels[index(x, y, c)]; }
    // The index of a channel by name, or nothing.
    std::optional<std::size_t> channelIndex(const std::string& name) const;

private:
    std::size_t index(int x, int y, std::size_t c) const {
        return (std::size_t(y) * std::size_t(width) + std::size_t(x)) * channels.size() + c;
    }
};

enum class ExrPixelType { Half, Float };
enum class ExrCompression { None, Zip, Zips, Piz, Dwaa, Dwab };

// CIE xy chromaticities of the primaries and white point (the EXR 'chromaticities' attribute).
struct Chromaticities {
    std::array<float, 2> red, green, blue, white;
};

struct ExrAttributes {
    std::map<std::string, std::string> strings;
    std::map<std::string, float> floats;
    std::map<std::string, int> ints;
    std::optional<Chromaticities> chromaticities;
};

struct ExrWriteOptions {
    ExrPixelType pixelType = ExrPixelType::Half;
    ExrCompression compression = ExrCompression::Zip;
    ExrAttributes attributes;
    // Half output: the name of an int attribute that records how many values were clamped to
    // the half range (none when empty).
    std::string clampedCountAttribute;
};

// The largest finite half float (IEEE 754 binary16).
inline constexpr float k_halfMax = 65504.0f;

// Parses "none", "zip", "zips", "piz", "dwaa", "dwab"; throws dustdome::Error otherwise.
ExrCompression parseExrCompression(const std::string& name);
const char* exrCompressionName(ExrCompression c);

// Writes img atomically. Throws dustdome::Error naming the file on failure.
// Half output holds no Inf and no NaN: finite values beyond ±65504 are clamped to ±65504 (they
// would round to ±Inf) and NaN becomes 0 (docs/color.md). Returns how many values were clamped
// (0 for float output, which is written as it is).
std::size_t writeExr(const std::filesystem::path& path, const Image& img, const ExrWriteOptions& options = {});

// Reads every channel as float (channels in the file's order, which EXR sorts by name).
// attributesOut, if given, receives the string, float and int attributes and chromaticities.
// Throws dustdome::Error naming the file on failure (missing, not an EXR, truncated).
Image readExr(const std::filesystem::path& path, ExrAttributes* attributesOut = nullptr);

// Sets OpenEXR's global thread pool (0: one thread per hardware thread). Called by tools.
void setExrThreadCount(int threads);
int exrThreadCount();

// The OpenEXR library version, e.g. "3.1.5".
std::string openExrVersion();

}  // namespace dustdome::image
