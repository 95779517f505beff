#pragma once
// The loaded OCIO config behind a ColorConfig (private to dustdome_color).
#include "dustdome/color/config.h"

#include <OpenColorIO/OpenColorIO.h>

namespace dustdome::color {

struct ColorConfig::Impl {
    OCIO_NAMESPACE::ConstConfigRcPtr config;
    ConfigOrigin origin = ConfigOrigin::Builtin;
    std::filesystem::path path;
};

}  // namespace dustdome::color
