#include "dustdome/render/auto_quality.h"
#include "dustdome/render/scene_preparer.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <glm/geometric.hpp>

namespace dustdome::render {

LevelDepthStats levelDepthStats(const volumes::DustGrid& level, const RenderOptics& optics) {
    LevelDepthStats s;
    s.voxelLength = level.voxelLength();
    // The bluest channel scatters the most (k_B = 1.324 at R_V = 3.1, DESIGN.md "Channels").
    const double k = std::max({optics.extinctionRatio.r, optics.extinctionRatio.g, optics.extinctionRatio.b});
    const double scale = k * optics.densityScale * s.voxelLength;
    double sum = 0.0, sum2 = 0.0;
    for (float v : level.values()) {
        const double tau = std::isfinite(v) && v > 0.0f ? scale * double(v) : 0.0;
        sum += tau;
        sum2 += tau * tau;
        s.maxVoxelDepth = std::max(s.maxVoxelDepth, tau);
    }
    const double n = double(std::max<std::size_t>(1, level.values().size()));
    s.meanVoxelDepth = sum / n;
    s.weightedVoxelDepth = sum > 0.0 ? sum2 / sum : 0.0;
    return s;
}

int recommendedMultiresLevels(const RenderScene& scene, const glm::dvec3& camera, int maxLevels,
                              double depthThreshold, double starClearance) {
    if (!scene.dust) return 0;
    const int available = std::min(maxLevels, scene.dust->levelCount() - 1);
    double nearestStar = std::numeric_limits<double>::infinity();
    for (const RenderStar& star : scene.stars) nearestStar = std::min(nearestStar, glm::distance(camera, star.position));
    int levels = 0;
    for (int i = 1; i <= available; ++i) {
        const LevelDepthStats stats = levelDepthStats(scene.dust->level(i), scene.optics);
        if (stats.weightedVoxelDepth < depthThreshold) break;
        if (!(nearestStar >= starClearance * stats.voxelLength)) break;
        levels = i;
    }
    return levels;
}

MarchSettings autoMarchSettings(const MarchSettings& preset, const RenderScene& scene, const glm::dvec3& camera) {
    MarchSettings s = preset;
    // Multiple scattering in object space holds every order: the hierarchy would add its
    // light a second time.
    if (scene.multipleScattering) {
        s.multiresLevels = 0;
        return s;
    }
    s.multiresLevels = std::min(preset.multiresLevels, recommendedMultiresLevels(scene, camera, preset.multiresLevels));
    return s;
}

MarchSettings frameMarchSettings(scene::QualityPreset preset, const RenderScene& scene,
                                 const glm::dvec3& camera) {
    return autoMarchSettings(presetSettings(preset), scene, camera);
}

long long multiresRayCount(int width, int height, int levels) {
    long long rays = 0;
    for (int i = 0; i <= levels; ++i) {
        const long long d = 1ll << i;
        rays += ((width + d - 1) / d) * ((height + d - 1) / d);
    }
    return rays;
}

}  // namespace dustdome::render
