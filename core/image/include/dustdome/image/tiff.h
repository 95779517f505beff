#pragma once
// TIFF previews (8 or 16 bits per sample), the same contract as writePng: display-encoded values
// stored as they are, straight alpha (EXTRASAMPLES = unassociated), atomic writes.
#include "dustdome/image/exr.h"

#include <filesystem>
#include <string>

namespace dustdome::image {

enum class TiffCompression { None, Deflate, Lzw };

struct TiffWriteOptions {
    int bitDepth = 16;  // 8 or 16
    bool dither = true;  // 8 bits: as PngWriteOptions::dither
    TiffCompression compression = TiffCompression::Deflate;
    std::string description;  // the ImageDescription tag, when not empty
};

// Channels as writePng. Throws dustdome::Error naming the file or the problem.
void writeTiff(const std::filesystem::path& path, const Image& img,
               const TiffWriteOptions& options = {});

struct TiffInfo {
    int bitDepth = 0;
    std::string description;
};

// Reads contiguous 8- or 16-bit grey/RGB TIFFs with an optional extra alpha sample as values in
// [0, 1] (channels Y/YA/RGB/RGBA). Good enough for tests.
Image readTiff(const std::filesystem::path& path, TiffInfo* info = nullptr);

}  // namespace dustdome::image
