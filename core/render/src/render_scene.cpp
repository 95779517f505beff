#include "dustdome/render/render_scene.h"

#include "dustdome/base/error.h"

#include <cmath>

namespace dustdome::render {

void RenderScene::validate() const {
    if (!dust || dust->levelCount() < 1) throw Error("render: the scene has no dust volume");
    if (!optics.table) throw Error("render: the scene has no scattering table");
    if (!(optics.albedo >= 0.0 && optics.albedo <= 1.0))
        throw Error("render: albedo must be in [0, 1] (got " + std::to_string(optics.albedo) + ")");
    if (!(optics.densityScale >= 0.0 && std::isfinite(optics.densityScale)))
        throw Error("render: the density scale must be finite and >= 0");
    for (std::size_t i = 0; i < stars.size(); ++i) {
        const RenderStar& s = stars[i];
        if (!s.illumination)
            throw Error("render: star " + std::to_string(i) + " has no illumination depths");
        if (s.illumination->levelCount() < dust->levelCount())
            throw Error("render: star " + std::to_string(i) + " has depths for " +
                        std::to_string(s.illumination->levelCount()) + " levels, the dust has " +
                        std::to_string(dust->levelCount()));
    }
}

}  // namespace dustdome::render
