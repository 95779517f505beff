#include "dustdome/image/jpeg.h"

#include "dustdome/base/atomic_file.h"
#include "dustdome/base/error.h"
#include "c_file.h"
#include "quantize.h"

#include <cerrno>
#include <csetjmp>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <vector>

#include <jpeglib.h>
#include <jerror.h>  // after jpeglib.h, which it needs

namespace dustdome::image {
namespace fs = std::filesystem;

namespace {
// libjpeg reports errors through error_exit, which must not return (libjpeg.txt, "Error
// handling"); it longjmps back here with the message formatted. As for libpng, the setjmp scopes
// hold only trivially destructible locals, so they live in the two functions below.
struct JpegErrors {
    jpeg_error_mgr mgr;
    std::jmp_buf jump;
    char message[JMSG_LENGTH_MAX] = "";
};

[[noreturn]] void onJpegError(j_common_ptr cinfo) {
    auto* errors = reinterpret_cast<JpegErrors*>(cinfo->err);
    (*cinfo->err->format_message)(cinfo, errors->message);
    std::longjmp(errors->jump, 1);
}
void onJpegMessage(j_common_ptr, int) {}  // warnings and trace output: not ours to print

struct JpegRows {
    JDIMENSION width, height;
    int components;
    int quality;
    const char* comment;
    std::size_t commentSize;
    const unsigned char* data;  // height rows of width * components bytes
};

bool compress(std::FILE* out, const JpegRows& r, JpegErrors& errors) {
    jpeg_compress_struct cinfo;
    cinfo.err = jpeg_std_error(&errors.mgr);
    errors.mgr.error_exit = onJpegError;
    errors.mgr.emit_message = onJpegMessage;
    if (setjmp(errors.jump)) {
        jpeg_destroy_compress(&cinfo);
        return false;
    }
    jpeg_create_compress(&cinfo);
    jpeg_stdio_dest(&cinfo, out);
    cinfo.image_width = r.width;
    cinfo.image_height = r.height;
    cinfo.input_components = r.components;
    cinfo.in_color_space = r.components == 3 ? JCS_RGB : JCS_GRAYSCALE;
    jpeg_set_defaults(&cinfo);
    jpeg_set_quality(&cinfo, r.quality, TRUE);
    // 4:4:4: no chroma subsampling (jpeg_set_defaults picks 2x2 for Y).
    for (int c = 0; c < cinfo.num_components; ++c) {
        cinfo.comp_info[c].h_samp_factor = 1;
        cinfo.comp_info[c].v_samp_factor = 1;
    }
    cinfo.optimize_coding = TRUE;
    jpeg_start_compress(&cinfo, TRUE);
    // A marker's payload is at most 65,533 bytes (ITU T.81 B.1.1.4: a 16-bit length that counts
    // itself).
    for (std::size_t at = 0; at < r.commentSize; at += 65533) {
        const std::size_t n = r.commentSize - at < 65533 ? r.commentSize - at : 65533;
        jpeg_write_marker(&cinfo, JPEG_COM, reinterpret_cast<const JOCTET*>(r.comment + at),
                          unsigned(n));
    }
    const std::size_t rowBytes = std::size_t(r.width) * std::size_t(r.components);
    while (cinfo.next_scanline < cinfo.image_height) {
        JSAMPROW row = const_cast<JSAMPROW>(r.data + std::size_t(cinfo.next_scanline) * rowBytes);
        jpeg_write_scanlines(&cinfo, &row, 1);
    }
    jpeg_finish_compress(&cinfo);
    jpeg_destroy_compress(&cinfo);
    return true;
}

struct JpegRead {
    JDIMENSION width = 0, height = 0;
    int components = 0;
    unsigned char* data = nullptr;  // std::malloc'ed: the caller frees it
    char* comment = nullptr;        // std::malloc'ed, commentSize bytes
    std::size_t commentSize = 0;
};

bool decompress(std::FILE* in, JpegRead& r, JpegErrors& errors) {
    jpeg_decompress_struct cinfo;
    cinfo.err = jpeg_std_error(&errors.mgr);
    errors.mgr.error_exit = onJpegError;
    errors.mgr.emit_message = onJpegMessage;
    if (setjmp(errors.jump)) {
        jpeg_destroy_decompress(&cinfo);
        std::free(r.data);
        std::free(r.comment);
        r.data = nullptr;
        r.comment = nullptr;
        return false;
    }
    jpeg_create_decompress(&cinfo);
    jpeg_stdio_src(&cinfo, in);
    jpeg_save_markers(&cinfo, JPEG_COM, 0xffff);
    jpeg_read_header(&cinfo, TRUE);
    cinfo.out_color_space = cinfo.num_components == 1 ? JCS_GRAYSCALE : JCS_RGB;
    jpeg_start_decompress(&cinfo);
    r.width = cinfo.output_width;
    r.height = cinfo.output_height;
    r.components = cinfo.output_components;
    for (jpeg_saved_marker_ptr m = cinfo.marker_list; m; m = m->next) r.commentSize += m->data_length;
    r.comment = static_cast<char*>(std::malloc(r.commentSize + 1));
    const std::size_t rowBytes = std::size_t(r.width) * std::size_t(r.components);
    r.data = static_cast<unsigned char*>(std::malloc(rowBytes * r.height));
    if (!r.data || !r.comment) ERREXIT(&cinfo, JERR_OUT_OF_MEMORY);
    std::size_t at = 0;
    for (jpeg_saved_marker_ptr m = cinfo.marker_list; m; m = m->next) {
        std::memcpy(r.comment + at, m->data, m->data_length);
        at += m->data_length;
    }
    while (cinfo.output_scanline < cinfo.output_height) {
        JSAMPROW row = r.data + std::size_t(cinfo.output_scanline) * rowBytes;
        jpeg_read_scanlines(&cinfo, &row, 1);
    }
    jpeg_finish_decompress(&cinfo);
    jpeg_destroy_decompress(&cinfo);
    return true;
}

using detail::File;
}  // namespace

void writeJpeg(const fs::path& path, const Image& img, const JpegWriteOptions& options) {
    const std::string what = "JPEG '" + path.string() + "'";
    detail::checkNotEmpty(img, what);
    if (options.quality < 1 || options.quality > 100)
        throw Error("cannot write " + what + ": quality must be between 1 and 100 (got " +
                    std::to_string(options.quality) + ")");
    detail::StoredChannels ch = detail::storedChannels(img, what);
    if (ch.alpha) {  // JPEG has no alpha channel
        ch.index.pop_back();
        ch.alpha = false;
    }
    const detail::Quantizer quantize = detail::quantizerFor(8, options.dither, ch);
    const std::size_t samples = ch.index.size();
    std::vector<unsigned char> data(std::size_t(img.width) * std::size_t(img.height) * samples);
    for (int y = 0; y < img.height; ++y)
        for (int x = 0; x < img.width; ++x)
            for (std::size_t s = 0; s < samples; ++s)
                data[(std::size_t(y) * std::size_t(img.width) + std::size_t(x)) * samples + s] =
                    static_cast<unsigned char>(quantize(img.at(x, y, ch.index[s]), x, y, s));

    AtomicFile file(path);
    File out = detail::openForWriting(file.tempPath(), what);
    JpegErrors errors;
    if (!compress(out.get(),
                  {JDIMENSION(img.width), JDIMENSION(img.height), int(samples), options.quality,
                   options.comment.data(), options.comment.size(), data.data()},
                  errors))
        throw Error("cannot write " + what + ": " + errors.message);
    detail::closeWritten(out, what);
    file.commit();
}

Image readJpeg(const fs::path& path, JpegInfo* info) {
    const std::string what = "cannot read JPEG '" + path.string() + "': ";
    File in = detail::openForReading(path, what);
    JpegErrors errors;
    JpegRead r;
    if (!decompress(in.get(), r, errors)) throw Error(what + errors.message);
    if (info) info->comment.assign(r.comment, r.commentSize);
    Image img(int(r.width), int(r.height),
              r.components == 1 ? std::vector<std::string>{"Y"}
                                : std::vector<std::string>{"R", "G", "B"});
    for (std::size_t i = 0; i < img.pixels.size(); ++i) img.pixels[i] = float(r.data[i]) / 255.0f;
    std::free(r.data);
    std::free(r.comment);
    return img;
}

}  // namespace dustdome::image
