#pragma once
// Shared by the PNG and TIFF writers (private to dustdome_image): which channels to store and how
// a float becomes an integer sample.
#include "dustdome/base/error.h"
#include "dustdome/image/exr.h"

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

namespace dustdome::image::detail {

// The image's channels in storage order: R,G,B[,A] or Y[,A].
struct StoredChannels {
    std::vector<std::size_t> index;
    bool color = false;
    bool alpha = false;
};

inline StoredChannels storedChannels(const Image& img, const std::string& what) {
    StoredChannels s;
    const auto r = img.channelIndex("R"), g = img.channelIndex("G"), b = img.channelIndex("B");
    const auto y = img.channelIndex("Y"), a = img.channelIndex("A");
    if (r && g && b) {
        s.index = {*r, *g, *b};
        s.color = true;
    } else if (y) {
        s.index = {*y};
    } else {
        std::string names;
        for (const auto& c : img.channels) names += (names.empty() ? "" : ",") + c;
        throw Error("cannot write " + what + ": it needs channels R,G,B or Y (the image has " +
                    (names.empty() ? std::string("none") : names) + ")");
    }
    if (a) {
        s.index.push_back(*a);
        s.alpha = true;
    }
    return s;
}

// [0, 1] → 0..maxValue, rounding to nearest; NaN → 0.
inline std::uint16_t quantize(float v, float maxValue) {
    if (!(v > 0.0f)) return 0;
    if (v >= 1.0f) return std::uint16_t(maxValue);
    return std::uint16_t(std::lround(v * maxValue));
}

inline void checkBitDepth(int bitDepth, const std::string& what) {
    if (bitDepth != 8 && bitDepth != 16)
        throw Error("cannot write " + what + ": bit depth must be 8 or 16 (got " +
                    std::to_string(bitDepth) + ")");
}

inline void checkNotEmpty(const Image& img, const std::string& what) {
    if (img.width <= 0 || img.height <= 0)
        throw Error("cannot write " + what + ": the image is empty (" + std::to_string(img.width) +
                    "x" + std::to_string(img.height) + ")");
}

}  // namespace dustdome::image::detail
