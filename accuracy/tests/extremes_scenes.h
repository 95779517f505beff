#pragma once
// Small owned scenes for the extremes suite (the render tests' helpers live in core/render/tests
// and are not shared; these are independent on purpose).
#include "dustdome/image/exr.h"
#include "dustdome/optics/extinction.h"
#include "dustdome/optics/scattering_table.h"
#include "dustdome/render/render_scene.h"
#include "dustdome/volumes/illumination.h"

#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <tuple>

namespace dustdome::accuracy::testing {

// A table per (albedo, g, τ_max), computed once per process with few photons (the extremes
// check finiteness and monotonicity, not the table's accuracy).
inline const optics::ScatteringTable& table(double albedo, double g, double tauMax = 10.0) {
    static std::mutex mutex;
    static std::map<std::tuple<double, double, double>, std::unique_ptr<optics::ScatteringTable>> tables;
    std::lock_guard lock(mutex);
    auto& slot = tables[{albedo, g, tauMax}];
    if (!slot) {
        optics::ScatteringTableParams p;
        p.albedo = albedo;
        p.phase = std::make_shared<optics::HenyeyGreenstein>(g);
        p.grid = {.tauCount = 41, .tauMin = 0.0, .tauMax = tauMax, .muBins = 36};
        p.photons = 8000;
        p.seed = 5;
        slot = std::make_unique<optics::ScatteringTable>(optics::computeScatteringTable(p));
    }
    return *slot;
}

struct Scene {
    std::unique_ptr<volumes::DustPyramid> pyramid;
    std::vector<std::unique_ptr<volumes::StarIllumination>> illumination;
    render::RenderScene scene;
};

inline std::unique_ptr<Scene> makeScene(const volumes::Box& box, volumes::GridDims dims,
                                        const std::function<double(glm::dvec3)>& dust,
                                        const std::vector<glm::dvec3>& stars, double albedo, double g,
                                        int levels = 1, double tauMax = 10.0) {
    const volumes::MemoryBudget budget = volumes::MemoryBudget::system();
    volumes::DustGrid grid(dims, box, budget, "extremes dust");
    for (int k = 0; k < dims.nz; ++k)
        for (int j = 0; j < dims.ny; ++j)
            for (int i = 0; i < dims.nx; ++i) grid.at(i, j, k) = float(dust(grid.voxelCenter(i, j, k)));
    auto s = std::make_unique<Scene>();
    s->pyramid = std::make_unique<volumes::DustPyramid>(std::move(grid), levels, budget);
    s->scene.dust = s->pyramid.get();
    for (const glm::dvec3& p : stars) {
        s->illumination.push_back(std::make_unique<volumes::StarIllumination>(*s->pyramid, p, budget));
        s->scene.stars.push_back({p, {1.0, 1.0, 1.0}, s->illumination.back().get()});
    }
    s->scene.optics.albedo = albedo;
    s->scene.optics.extinctionRatio = optics::channelExtinctionRatios(3.1);
    s->scene.optics.table = &table(albedo, g, tauMax);
    return s;
}

inline bool allFinite(const std::vector<float>& v) {
    for (float x : v)
        if (!std::isfinite(x)) return false;
    return true;
}

// The 2 pc box of the renderer extremes (CPU and GPU) and its per-voxel optical depths from 0 to
// 1e4 (on 8 voxels over 2 pc, voxel 0.25 pc: σ = 4 τ per pc).
inline const volumes::Box k_extremesBox{{-1, -1, -1}, {2, 2, 2}};
inline constexpr double k_tauPerVoxel[] = {0.0, 1e-6, 1e-3, 0.1, 1.0, 10.0, 100.0, 1e3, 1e4};

// The sum of channel c over an image.
inline double channelSum(const image::Image& img, std::size_t c) {
    double s = 0.0;
    for (int y = 0; y < img.height; ++y)
        for (int x = 0; x < img.width; ++x) s += double(img.at(x, y, c));
    return s;
}

}  // namespace dustdome::accuracy::testing
