#pragma once
// Color management through OpenColorIO 2.1 (Debian 12). docs/color.md describes the working
// space, the built-in config and how a studio's config replaces it.
#include <filesystem>
#include <optional>
#include <string>

namespace dustdome::color {

// The OpenColorIO library version, e.g. "2.1.2".
std::string ocioVersion();

// Which OCIO config is active and where it comes from: the file given by --ocio when there is
// one, otherwise $OCIO when it is set and not empty, otherwise dustdome's built-in config
// (core/color/config/dustdome.ocio, embedded at build time). Throws dustdome::Error if the
// chosen file does not load or does not validate, with OCIO's reason.
struct ConfigDescription {
    std::string source;  // "--ocio", "$OCIO" or "built-in"
    std::string path;    // the file, when there is one
    std::string name;    // the config's name, if it has one
    int colorSpaces = 0;
    int displays = 0;
};
ConfigDescription activeConfig(
    const std::optional<std::filesystem::path>& ocioOption = std::nullopt);

}  // namespace dustdome::color
