#include "dustdome/color/ocio.h"

#include "config_impl.h"
#include "dustdome/color/config.h"

#include <OpenColorIO/OpenColorIO.h>

namespace OCIO = OCIO_NAMESPACE;

namespace dustdome::color {

std::string ocioVersion() {
    return OCIO::GetVersion();
}

ConfigDescription activeConfig(const std::optional<std::filesystem::path>& ocioOption) {
    const ColorConfig config = ColorConfig::select(ocioOption);
    ConfigDescription d;
    switch (config.origin()) {
        case ConfigOrigin::Builtin:
            d.source = "built-in";
            break;
        case ConfigOrigin::Environment:
            d.source = "$OCIO";
            break;
        case ConfigOrigin::File:
            d.source = "--ocio";
            break;
    }
    d.path = config.path().string();
    d.name = config.name();
    d.colorSpaces = config.impl().config->getNumColorSpaces();
    d.displays = config.impl().config->getNumDisplays();
    return d;
}

}  // namespace dustdome::color
