#pragma once
// Shared by the PNG and TIFF writers (private to dustdome_image): which channels to store and how
// a float becomes an integer sample.
#include "dustdome/base/error.h"
#include "dustdome/image/exr.h"

#include <algorithm>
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

// The PCG hash (O'Neill 2014, "PCG: a family of simple fast space-efficient statistically good
// algorithms for random number generation"; the "pcg" of Jarzynski & Olano, "Hash Functions for
// GPU Rendering", JCGT 9(3), 2020, which ranks it best of the fast ones).
inline std::uint32_t pcgHash(std::uint32_t v) {
    const std::uint32_t state = v * 747796405u + 2891336453u;
    const std::uint32_t word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
    return (word >> 22u) ^ word;
}

// Uniform in [0, 1) from the top 24 bits (exact in a float).
inline float unitFloat(std::uint32_t h) { return float(h >> 8) * (1.0f / 16777216.0f); }

// Triangular-PDF dither of the sample (x, y, s) in units of one step: the sum of two
// independent uniforms on [-1/2, 1/2), triangular on (-1, 1). TPDF dither of 2 LSB peak to peak
// is the least that makes both the mean and the variance of the total error independent of the
// signal (Lipshitz, Wannamaker & Vanderkooy, "Quantization and Dither: A Theoretical Survey",
// J. Audio Eng. Soc. 40(5), 1992, section 3), so a smooth gradient quantizes to noise of constant
// power (1/4 LSB², std 1/2 LSB) around the true value instead of steps. A pure function of the
// position (nested PCG, Jarzynski & Olano section 2): the same pixel gets the same dither in
// every frame, so a still shot does not shimmer.
inline float tpdfDither(std::uint32_t x, std::uint32_t y, std::uint32_t s) {
    const std::uint32_t h1 = pcgHash(x + pcgHash(y + pcgHash(s)));
    const std::uint32_t h2 = pcgHash(h1);
    return unitFloat(h1) + unitFloat(h2) - 1.0f;
}

// quantize with tpdfDither added before rounding. Values at or beyond the rails (≤ 0, ≥ 1, NaN)
// are stored exactly, undithered: black outside the dome stays 0 and white stays white; within
// 1/2 LSB of a rail the dither is clipped there, so the mean errs there by at most 1/8 LSB toward
// the inside (the triangle's mass beyond −1/2 LSB, which would have rounded to −1).
inline std::uint16_t quantizeDithered(float v, float maxValue, std::uint32_t x, std::uint32_t y,
                                      std::uint32_t s) {
    if (!(v > 0.0f)) return 0;
    if (v >= 1.0f) return std::uint16_t(maxValue);
    const float q = std::floor(v * maxValue + tpdfDither(x, y, s) + 0.5f);
    return std::uint16_t(std::clamp(q, 0.0f, maxValue));
}

// How a writer turns a sample into an integer: 8-bit colour samples dithered (when asked),
// 16-bit ones and alpha rounded (a 16-bit step, 1/65535, is far below what an eye or a
// projector resolves; alpha keeps exact edges).
struct Quantizer {
    float maxValue;
    bool dither;
    std::size_t colorSamples;  // samples [0, colorSamples) of a pixel are colour, the rest alpha
    std::uint16_t operator()(float v, int x, int y, std::size_t s) const {
        if (dither && s < colorSamples)
            return quantizeDithered(v, maxValue, std::uint32_t(x), std::uint32_t(y), std::uint32_t(s));
        return quantize(v, maxValue);
    }
};

inline Quantizer quantizerFor(int bitDepth, bool dither, const StoredChannels& ch) {
    return {bitDepth == 16 ? 65535.0f : 255.0f, dither && bitDepth == 8,
            ch.index.size() - (ch.alpha ? 1 : 0)};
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
