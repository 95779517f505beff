// The build step that makes the embedded catalog (core/sky/CMakeLists.txt):
//     dustdome_sky_builtin STARS.DAT MAGNITUDE_LIMIT OUT.ddstars
// the same conversion as `dustdome sky convert` (sky::parseKStarsCatalog).
#include "dustdome/base/error.h"
#include "dustdome/sky/catalog.h"

#include <cstdio>
#include <fstream>
#include <string>

int main(int argc, char** argv) {
    if (argc != 4) {
        std::fprintf(stderr, "usage: dustdome_sky_builtin STARS.DAT MAGNITUDE_LIMIT OUT\n");
        return 2;
    }
    try {
        std::ifstream in(argv[1]);
        if (!in)
            throw dustdome::Error(std::string(argv[1]) +
                                  ": cannot open (install kstars-data: scripts/setup)");
        const dustdome::sky::StarCatalog c =
            dustdome::sky::parseKStarsCatalog(in, argv[1], std::stod(argv[2]));
        c.write(argv[3]);
        std::printf("%zu stars to V = %s in %s\n", c.stars.size(), argv[2], argv[3]);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "dustdome_sky_builtin: %s\n", e.what());
        return 1;
    }
    return 0;
}
