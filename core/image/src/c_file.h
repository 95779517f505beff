#pragma once
// C stdio files for the libpng and libjpeg readers and writers (private to dustdome_image): a
// handle that closes itself, and the opening and closing checks both codecs make, with the
// messages they share.
#include "dustdome/base/error.h"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <string>

namespace dustdome::image::detail {

struct FileCloser {
    void operator()(std::FILE* f) const {
        if (f) std::fclose(f);
    }
};
using File = std::unique_ptr<std::FILE, FileCloser>;

// `what` is the message's start, "cannot read PNG 'F': ".
inline File openForReading(const std::filesystem::path& path, const std::string& what) {
    File in(std::fopen(path.c_str(), "rb"));
    if (!in) throw Error(what + (errno == ENOENT ? std::string("no such file") : std::strerror(errno)));
    return in;
}

// `what` names the file, "JPEG 'F'".
inline File openForWriting(const std::filesystem::path& temporary, const std::string& what) {
    File out(std::fopen(temporary.c_str(), "wb"));
    if (!out) throw Error("cannot write " + what + ": " + std::strerror(errno));
    return out;
}

// Flushes and closes a file being written; throws when anything failed on the way.
inline void closeWritten(File& out, const std::string& what) {
    if (std::fflush(out.get()) != 0 || std::ferror(out.get()))
        throw Error("cannot write " + what + ": " + std::strerror(errno));
    out.reset();
}

}  // namespace dustdome::image::detail
