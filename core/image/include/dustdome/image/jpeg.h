#pragma once
// JPEG review frames (8 bits, baseline, libjpeg-turbo from Debian): display-encoded values stored
// as they are, as writePng does, dithered before quantization (src/quantize.h), without chroma
// subsampling (4:2:0 would bleed a star's colour into its neighbours). JPEG has no alpha: an A
// channel is dropped, so give it an opaque image (image::flattenOverBlack). Atomic writes.
#include "dustdome/image/exr.h"

#include <filesystem>
#include <string>

namespace dustdome::image {

struct JpegWriteOptions {
    int quality = 95;     // libjpeg's quality scale, 1-100 (its jpeg_set_quality)
    bool dither = true;   // as PngWriteOptions::dither
    std::string comment;  // a COM marker (split into several past 65,533 bytes), when not empty
};

// Channels R, G, B (or Y for grey), as writePng takes them. Throws dustdome::Error naming the
// file or the problem.
void writeJpeg(const std::filesystem::path& path, const Image& img,
               const JpegWriteOptions& options = {});

struct JpegInfo {
    std::string comment;  // the COM markers, concatenated in file order
};

// Reads a baseline or progressive JPEG as values in [0, 1], channels R, G, B (or Y).
Image readJpeg(const std::filesystem::path& path, JpegInfo* info = nullptr);

}  // namespace dustdome::image
