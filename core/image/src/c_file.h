#pragma once
// A C stdio file that closes itself, for the libpng and libjpeg readers and writers (private to
// dustdome_image).
#include <cstdio>
#include <memory>

namespace dustdome::image::detail {

struct FileCloser {
    void operator()(std::FILE* f) const {
        if (f) std::fclose(f);
    }
};
using File = std::unique_ptr<std::FILE, FileCloser>;

}  // namespace dustdome::image::detail
