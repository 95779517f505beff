#include "dustdome/image/png.h"

#include "dustdome/base/atomic_file.h"
#include "dustdome/base/error.h"
#include "c_file.h"
#include "quantize.h"

#include <png.h>

#include <cerrno>
#include <csetjmp>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>

namespace dustdome::image {
namespace fs = std::filesystem;

namespace {
// libpng reports errors by longjmp (libpng manual §IV); C++ exceptions must not cross its C
// frames. The handlers record the message, and the setjmp scopes below hold only objects that
// were constructed before setjmp.
struct PngErrors {
    char message[256] = "";
};

[[noreturn]] void onPngError(png_structp png, png_const_charp msg) {
    auto* errors = static_cast<PngErrors*>(png_get_error_ptr(png));
    std::snprintf(errors->message, sizeof errors->message, "%s", msg);
    png_longjmp(png, 1);
}
void onPngWarning(png_structp, png_const_charp) {}

// The setjmp scopes hold only trivially destructible locals (libpng manual §IV: no C++ objects
// may be skipped by its longjmp), so they live in these two functions.
struct PngRows {
    png_uint_32 width, height;
    int bitDepth, colorType;
    png_text* text;
    int textCount;
    png_bytep* rows;
};

bool writeRows(std::FILE* out, const PngRows& r, PngErrors& errors) {
    png_structp png =
        png_create_write_struct(PNG_LIBPNG_VER_STRING, &errors, onPngError, onPngWarning);
    png_infop info = png ? png_create_info_struct(png) : nullptr;
    if (!png || !info) {
        png_destroy_write_struct(&png, &info);
        std::snprintf(errors.message, sizeof errors.message, "out of memory");
        return false;
    }
    if (setjmp(png_jmpbuf(png))) {
        png_destroy_write_struct(&png, &info);
        return false;
    }
    png_init_io(png, out);
    png_set_IHDR(png, info, r.width, r.height, r.bitDepth, r.colorType, PNG_INTERLACE_NONE,
                 PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    if (r.textCount > 0) png_set_text(png, info, r.text, r.textCount);
    png_set_rows(png, info, r.rows);
    png_write_png(png, info, PNG_TRANSFORM_IDENTITY, nullptr);
    png_destroy_write_struct(&png, &info);
    return true;
}

struct PngRead {
    png_structp png = nullptr;
    png_infop info = nullptr;
    png_uint_32 width = 0, height = 0;
    int bitDepth = 0, channels = 0;
    std::size_t rowBytes = 0;
    unsigned char* data = nullptr;  // std::malloc'ed: the caller frees it
};

// Reads the whole image after the 8 signature bytes. On success r.png and r.info stay alive for
// png_get_text; the caller destroys them.
bool readRows(std::FILE* in, PngRead& r, PngErrors& errors) {
    r.png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &errors, onPngError, onPngWarning);
    r.info = r.png ? png_create_info_struct(r.png) : nullptr;
    if (!r.png || !r.info) {
        png_destroy_read_struct(&r.png, &r.info, nullptr);
        std::snprintf(errors.message, sizeof errors.message, "out of memory");
        return false;
    }
    // volatile: assigned after setjmp and read after a longjmp (C11 §7.13.2.1).
    png_bytep* volatile rows = nullptr;
    if (setjmp(png_jmpbuf(r.png))) {
        png_destroy_read_struct(&r.png, &r.info, nullptr);
        std::free(rows);
        std::free(r.data);
        r.data = nullptr;
        return false;
    }
    png_init_io(r.png, in);
    png_set_sig_bytes(r.png, 8);
    png_read_info(r.png, r.info);
    png_set_expand(r.png);  // palettes to RGB, low-bit grey to 8 bits, tRNS to alpha
    png_read_update_info(r.png, r.info);
    r.width = png_get_image_width(r.png, r.info);
    r.height = png_get_image_height(r.png, r.info);
    r.bitDepth = png_get_bit_depth(r.png, r.info);
    r.channels = png_get_channels(r.png, r.info);
    r.rowBytes = png_get_rowbytes(r.png, r.info);
    r.data = static_cast<unsigned char*>(std::malloc(r.rowBytes * r.height));
    rows = static_cast<png_bytep*>(std::malloc(sizeof(png_bytep) * r.height));
    if (!r.data || !rows) png_error(r.png, "out of memory");
    for (png_uint_32 y = 0; y < r.height; ++y) rows[y] = r.data + y * r.rowBytes;
    png_read_image(r.png, rows);
    png_read_end(r.png, nullptr);
    std::free(rows);
    return true;
}

using detail::File;
}  // namespace

void writePng(const fs::path& path, const Image& img, const PngWriteOptions& options) {
    const std::string what = "PNG '" + path.string() + "'";
    detail::checkBitDepth(options.bitDepth, what);
    detail::checkNotEmpty(img, what);
    const detail::StoredChannels ch = detail::storedChannels(img, what);
    for (const auto& [key, value] : options.text)
        if (key.empty() || key.size() > 79)
            throw Error("cannot write " + what + ": text keyword '" + key +
                        "' must have 1 to 79 characters");

    // Rows in PNG's sample layout: 8-bit samples, or 16-bit big-endian ones (PNG spec §7.1).
    const std::size_t samples = ch.index.size();
    const std::size_t bytesPerSample = options.bitDepth == 16 ? 2 : 1;
    const detail::Quantizer quantize = detail::quantizerFor(options.bitDepth, options.dither, ch);
    const std::size_t rowBytes = std::size_t(img.width) * samples * bytesPerSample;
    std::vector<unsigned char> data(rowBytes * std::size_t(img.height));
    std::vector<png_bytep> rows(std::size_t(img.height));
    for (int y = 0; y < img.height; ++y) {
        unsigned char* row = data.data() + std::size_t(y) * rowBytes;
        rows[std::size_t(y)] = row;
        for (int x = 0; x < img.width; ++x)
            for (std::size_t s = 0; s < samples; ++s) {
                const std::uint16_t q = quantize(img.at(x, y, ch.index[s]), x, y, s);
                unsigned char* p = row + (std::size_t(x) * samples + s) * bytesPerSample;
                if (bytesPerSample == 2) {
                    p[0] = static_cast<unsigned char>(q >> 8);
                    p[1] = static_cast<unsigned char>(q & 0xff);
                } else {
                    p[0] = static_cast<unsigned char>(q);
                }
            }
    }
    std::vector<png_text> text;
    for (const auto& [key, value] : options.text) {
        png_text t{};
        t.compression = PNG_TEXT_COMPRESSION_NONE;
        t.key = const_cast<char*>(key.c_str());
        t.text = const_cast<char*>(value.c_str());
        t.text_length = value.size();
        text.push_back(t);
    }
    const int colorType = ch.color ? (ch.alpha ? PNG_COLOR_TYPE_RGB_ALPHA : PNG_COLOR_TYPE_RGB)
                                   : (ch.alpha ? PNG_COLOR_TYPE_GRAY_ALPHA : PNG_COLOR_TYPE_GRAY);

    AtomicFile file(path);
    File out = detail::openForWriting(file.tempPath(), what);
    PngErrors errors;
    if (!writeRows(out.get(),
                   {png_uint_32(img.width), png_uint_32(img.height), options.bitDepth, colorType,
                    text.data(), int(text.size()), rows.data()},
                   errors))
        throw Error("cannot write " + what + ": " + errors.message);
    detail::closeWritten(out, what);
    file.commit();
}

Image readPng(const fs::path& path, PngInfo* infoOut) {
    const std::string what = "cannot read PNG '" + path.string() + "': ";
    File in = detail::openForReading(path, what);
    unsigned char signature[8] = {};
    if (std::fread(signature, 1, 8, in.get()) != 8 || png_sig_cmp(signature, 0, 8) != 0)
        throw Error(what + "not a PNG file");

    PngErrors errors;
    PngRead r;
    if (!readRows(in.get(), r, errors)) throw Error(what + errors.message);
    if (infoOut) {
        infoOut->bitDepth = r.bitDepth;
        infoOut->text.clear();
        png_textp text = nullptr;
        const int count = png_get_text(r.png, r.info, &text, nullptr);
        for (int i = 0; i < count; ++i)
            infoOut->text[text[i].key] = std::string(text[i].text, text[i].text_length);
    }
    static const std::vector<std::string> k_names[] = {
        {"Y"}, {"Y", "A"}, {"R", "G", "B"}, {"R", "G", "B", "A"}};
    Image img(int(r.width), int(r.height), k_names[r.channels - 1]);
    const float scale = r.bitDepth == 16 ? 1.0f / 65535.0f : 1.0f / 255.0f;
    const std::size_t samples = std::size_t(r.width) * std::size_t(r.channels);
    for (png_uint_32 y = 0; y < r.height; ++y) {
        const unsigned char* row = r.data + std::size_t(y) * r.rowBytes;
        for (std::size_t i = 0; i < samples; ++i) {
            // 16-bit samples are big-endian (PNG spec §7.1).
            const unsigned v =
                r.bitDepth == 16 ? unsigned(row[2 * i]) << 8 | row[2 * i + 1] : row[i];
            img.pixels[std::size_t(y) * samples + i] = float(v) * scale;
        }
    }
    png_destroy_read_struct(&r.png, &r.info, nullptr);
    std::free(r.data);
    return img;
}

}  // namespace dustdome::image
