#include "dustdome/color/ocio.h"

#include "dustdome/base/error.h"

#include <OpenColorIO/OpenColorIO.h>

#include <cstdlib>

namespace OCIO = OCIO_NAMESPACE;

namespace dustdome::color {

std::string ocioVersion() { return OCIO::GetVersion(); }

ConfigDescription activeConfig() {
    ConfigDescription d;
    OCIO::ConstConfigRcPtr config;
    const char* env = std::getenv("OCIO");
    try {
        if (env && *env) {
            d.source = "$OCIO";
            d.path = env;
            config = OCIO::Config::CreateFromFile(env);
        } else {
            d.source = "raw";
            config = OCIO::Config::CreateRaw();
        }
    } catch (const OCIO::Exception& e) {
        throw Error("cannot load the OpenColorIO config '" + d.path + "' named by $OCIO: " + e.what());
    }
    d.name = config->getName() ? config->getName() : "";
    d.colorSpaces = config->getNumColorSpaces();
    d.displays = config->getNumDisplays();
    return d;
}

}  // namespace dustdome::color
