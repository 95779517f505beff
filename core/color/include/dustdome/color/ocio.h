#pragma once
// Color management through OpenColorIO 2.1 (Debian 12).
#include <string>

namespace dustdome::color {

// The OpenColorIO library version, e.g. "2.1.2".
std::string ocioVersion();

// Which OCIO config is active and where it comes from: $OCIO when it is set (validated by
// loading it), otherwise OCIO's raw config. Throws dustdome::Error if $OCIO names a config that
// does not load, with OCIO's reason.
struct ConfigDescription {
    std::string source;  // "$OCIO" or "raw"
    std::string path;    // the file, when there is one
    std::string name;    // the config's name, if it has one
    int colorSpaces = 0;
    int displays = 0;
};
ConfigDescription activeConfig();

}  // namespace dustdome::color
