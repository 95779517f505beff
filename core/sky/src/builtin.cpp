// The catalog to V = 6.5 that the build converts from kstars-data (core/sky/CMakeLists.txt) and
// embeds (cmake/EmbedFiles.cmake).
#include "dustdome/base/check.h"
#include "dustdome/base/embedded_file.h"
#include "dustdome/sky/catalog.h"

namespace dustdome::sky_data {
std::span<const EmbeddedFile> embeddedFiles();
}

namespace dustdome::sky {

const StarCatalog& StarCatalog::builtin() {
    static const StarCatalog c = [] {
        const EmbeddedFile* f = findEmbeddedFile(sky_data::embeddedFiles(), "builtin.ddstars");
        DD_CHECK(f != nullptr);
        return fromBytes(std::as_bytes(std::span(f->source.data(), f->source.size())), f->path);
    }();
    return c;
}

}  // namespace dustdome::sky
