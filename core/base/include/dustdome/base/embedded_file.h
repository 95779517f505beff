#pragma once
// A file embedded into the binary at build time (cmake/EmbedFiles.cmake): shaders, the built-in
// OCIO config, the default show.
#include <span>
#include <string_view>

namespace dustdome {

struct EmbeddedFile {
    const char* name;         // relative to its embedding root; what lookups and #include use
    const char* path;         // relative to the project root; what error messages print
    std::string_view source;  // the file's bytes
};

// The entry named `name`, or nullptr.
inline const EmbeddedFile* findEmbeddedFile(std::span<const EmbeddedFile> files,
                                            std::string_view name) {
    for (const EmbeddedFile& f : files)
        if (name == f.name) return &f;
    return nullptr;
}

}  // namespace dustdome
