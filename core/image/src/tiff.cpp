#include "dustdome/image/tiff.h"

#include "dustdome/base/atomic_file.h"
#include "dustdome/base/error.h"
#include "quantize.h"

#include <tiffio.h>

#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <mutex>

namespace dustdome::image {
namespace fs = std::filesystem;

namespace {
// libtiff 4.5 reports through process-wide handlers; keep the last message per thread so that
// the error names what libtiff said.
thread_local std::string t_tiffMessage;

void onTiffError(const char* module, const char* fmt, va_list ap) {
    char buf[512];
    std::vsnprintf(buf, sizeof buf, fmt, ap);
    t_tiffMessage = module ? std::string(module) + ": " + buf : std::string(buf);
}
void onTiffWarning(const char*, const char*, va_list) {}

void installHandlers() {
    static std::once_flag once;
    std::call_once(once, [] {
        TIFFSetErrorHandler(onTiffError);
        TIFFSetWarningHandler(onTiffWarning);
    });
}

std::string lastTiffMessage() {
    return t_tiffMessage.empty() ? "libtiff failed" : t_tiffMessage;
}

struct TiffCloser {
    void operator()(TIFF* t) const {
        if (t) TIFFClose(t);
    }
};
using TiffFile = std::unique_ptr<TIFF, TiffCloser>;

uint16_t tiffCompression(TiffCompression c) {
    switch (c) {
        case TiffCompression::None:
            return COMPRESSION_NONE;
        case TiffCompression::Deflate:
            return COMPRESSION_ADOBE_DEFLATE;
        case TiffCompression::Lzw:
            return COMPRESSION_LZW;
    }
    return COMPRESSION_NONE;
}
}  // namespace

void writeTiff(const fs::path& path, const Image& img, const TiffWriteOptions& options) {
    const std::string what = "TIFF '" + path.string() + "'";
    detail::checkBitDepth(options.bitDepth, what);
    detail::checkNotEmpty(img, what);
    const detail::StoredChannels ch = detail::storedChannels(img, what);
    installHandlers();
    t_tiffMessage.clear();

    AtomicFile file(path);
    {
        TiffFile tif(TIFFOpen(file.tempPath().c_str(), "w"));
        if (!tif) throw Error("cannot write " + what + ": " + lastTiffMessage());
        const uint16_t samples = uint16_t(ch.index.size());
        TIFFSetField(tif.get(), TIFFTAG_IMAGEWIDTH, uint32_t(img.width));
        TIFFSetField(tif.get(), TIFFTAG_IMAGELENGTH, uint32_t(img.height));
        TIFFSetField(tif.get(), TIFFTAG_SAMPLESPERPIXEL, samples);
        TIFFSetField(tif.get(), TIFFTAG_BITSPERSAMPLE, uint16_t(options.bitDepth));
        TIFFSetField(tif.get(), TIFFTAG_SAMPLEFORMAT, uint16_t(SAMPLEFORMAT_UINT));
        TIFFSetField(tif.get(), TIFFTAG_ORIENTATION, uint16_t(ORIENTATION_TOPLEFT));
        TIFFSetField(tif.get(), TIFFTAG_PLANARCONFIG, uint16_t(PLANARCONFIG_CONTIG));
        TIFFSetField(tif.get(), TIFFTAG_PHOTOMETRIC,
                     uint16_t(ch.color ? PHOTOMETRIC_RGB : PHOTOMETRIC_MINISBLACK));
        TIFFSetField(tif.get(), TIFFTAG_COMPRESSION, tiffCompression(options.compression));
        if (options.compression != TiffCompression::None)
            TIFFSetField(tif.get(), TIFFTAG_PREDICTOR, uint16_t(PREDICTOR_HORIZONTAL));
        if (ch.alpha) {
            const uint16_t extra[] = {EXTRASAMPLE_UNASSALPHA};  // straight alpha (TIFF 6.0 §18)
            TIFFSetField(tif.get(), TIFFTAG_EXTRASAMPLES, uint16_t(1), extra);
        }
        TIFFSetField(tif.get(), TIFFTAG_SOFTWARE, "dustdome");
        if (!options.description.empty())
            TIFFSetField(tif.get(), TIFFTAG_IMAGEDESCRIPTION, options.description.c_str());
        TIFFSetField(tif.get(), TIFFTAG_ROWSPERSTRIP, TIFFDefaultStripSize(tif.get(), 0));

        const detail::Quantizer quantize = detail::quantizerFor(options.bitDepth, options.dither, ch);
        const std::size_t n = std::size_t(img.width) * samples;
        std::vector<uint8_t> row8(options.bitDepth == 8 ? n : 0);
        std::vector<uint16_t> row16(
            options.bitDepth == 16 ? n : 0);  // native order; libtiff records it
        for (int y = 0; y < img.height; ++y) {
            for (int x = 0; x < img.width; ++x)
                for (std::size_t s = 0; s < samples; ++s) {
                    const uint16_t q = quantize(img.at(x, y, ch.index[s]), x, y, s);
                    const std::size_t i = std::size_t(x) * samples + s;
                    if (options.bitDepth == 16)
                        row16[i] = q;
                    else
                        row8[i] = uint8_t(q);
                }
            void* row = options.bitDepth == 16 ? static_cast<void*>(row16.data())
                                               : static_cast<void*>(row8.data());
            if (TIFFWriteScanline(tif.get(), row, uint32_t(y), 0) < 0)
                throw Error("cannot write " + what + ": " + lastTiffMessage());
        }
        if (!TIFFFlush(tif.get())) throw Error("cannot write " + what + ": " + lastTiffMessage());
    }
    file.commit();
}

Image readTiff(const fs::path& path, TiffInfo* info) {
    const std::string what = "cannot read TIFF '" + path.string() + "': ";
    if (!fs::exists(path)) throw Error(what + "no such file");
    installHandlers();
    t_tiffMessage.clear();
    TiffFile tif(TIFFOpen(path.c_str(), "r"));
    if (!tif) throw Error(what + lastTiffMessage());
    uint32_t width = 0, height = 0;
    uint16_t samples = 1, bits = 8, planar = PLANARCONFIG_CONTIG,
             photometric = PHOTOMETRIC_MINISBLACK;
    uint16_t format = SAMPLEFORMAT_UINT;
    TIFFGetField(tif.get(), TIFFTAG_IMAGEWIDTH, &width);
    TIFFGetField(tif.get(), TIFFTAG_IMAGELENGTH, &height);
    TIFFGetFieldDefaulted(tif.get(), TIFFTAG_SAMPLESPERPIXEL, &samples);
    TIFFGetFieldDefaulted(tif.get(), TIFFTAG_BITSPERSAMPLE, &bits);
    TIFFGetFieldDefaulted(tif.get(), TIFFTAG_PLANARCONFIG, &planar);
    TIFFGetFieldDefaulted(tif.get(), TIFFTAG_SAMPLEFORMAT, &format);
    TIFFGetField(tif.get(), TIFFTAG_PHOTOMETRIC, &photometric);
    const bool color = photometric == PHOTOMETRIC_RGB;
    const uint16_t wanted = color ? 3 : 1;
    if ((bits != 8 && bits != 16) || format != SAMPLEFORMAT_UINT || planar != PLANARCONFIG_CONTIG ||
        (samples != wanted && samples != wanted + 1) ||
        (photometric != PHOTOMETRIC_RGB && photometric != PHOTOMETRIC_MINISBLACK))
        throw Error(what + "unsupported layout (" + std::to_string(samples) + " samples of " +
                    std::to_string(bits) + " bits, photometric " + std::to_string(photometric) +
                    "); readTiff reads contiguous 8/16-bit unsigned grey or RGB");
    if (info) {
        info->bitDepth = bits;
        char* description = nullptr;
        info->description =
            TIFFGetField(tif.get(), TIFFTAG_IMAGEDESCRIPTION, &description) && description
                ? description
                : "";
    }
    std::vector<std::string> names =
        color ? std::vector<std::string>{"R", "G", "B"} : std::vector<std::string>{"Y"};
    if (samples == wanted + 1) names.push_back("A");
    Image img(int(width), int(height), names);
    std::vector<uint8_t> row(std::size_t(TIFFScanlineSize(tif.get())));
    const float scale = bits == 16 ? 1.0f / 65535.0f : 1.0f / 255.0f;
    for (uint32_t y = 0; y < height; ++y) {
        if (TIFFReadScanline(tif.get(), row.data(), y, 0) < 0)
            throw Error(what + lastTiffMessage());
        for (uint32_t i = 0; i < width * samples; ++i) {
            unsigned v = row[i];
            if (bits == 16) {
                uint16_t s;
                std::memcpy(&s, row.data() + 2 * i, 2);  // libtiff swabs to native order
                v = s;
            }
            img.pixels[std::size_t(y) * width * samples + i] = float(v) * scale;
        }
    }
    return img;
}

}  // namespace dustdome::image
