#pragma once
// PNG previews (8 or 16 bits per sample). The writer stores display-encoded values as they are
// (no transfer function of its own): run frames through color::DisplayTransform first. Alpha is
// straight (unassociated), as the PNG specification requires. Writing is atomic (AtomicFile).
#include "dustdome/image/exr.h"

#include <filesystem>
#include <map>
#include <string>

namespace dustdome::image {

struct PngWriteOptions {
    int bitDepth = 8;                         // 8 or 16
    // 8 bits: triangular-PDF dither of ±1 step before rounding (detail::tpdfDither in
    // src/quantize.h; docs/color.md "8-bit outputs"), so that dark gradients do not band.
    // Deterministic per pixel. Alpha and 16-bit samples are rounded undithered.
    bool dither = true;
    std::map<std::string, std::string> text;  // tEXt chunks (keywords of 1-79 Latin-1 characters)
};

// Channels are taken by name: R, G, B (and A when present) for colour, else Y (and A) for grey.
// Each value is clamped to [0, 1] (NaN as 0) and rounded to the nearest of 2^bitDepth − 1 steps
// (8-bit colour after the dither; values at 0 and 1 exactly are stored exactly).
// Throws dustdome::Error naming the file or the problem.
void writePng(const std::filesystem::path& path, const Image& img,
              const PngWriteOptions& options = {});

struct PngInfo {
    int bitDepth = 0;
    std::map<std::string, std::string> text;
};

// Reads 8- or 16-bit grey, grey+alpha, RGB or RGBA PNGs as values in [0, 1] with channels
// Y/YA/RGB/RGBA (palettes are expanded to RGB). Good enough for tests and contact sheets.
Image readPng(const std::filesystem::path& path, PngInfo* info = nullptr);

}  // namespace dustdome::image
