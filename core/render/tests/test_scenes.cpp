#include "test_scenes.h"

#include "dustdome/optics/extinction.h"

#include <map>
#include <tuple>
#include <mutex>

namespace dustdome::render::testing {

const optics::ScatteringTable& testTable(double albedo, double g, double tauMax,
                                         std::uint64_t photons) {
    static std::mutex mutex;
    static std::map<std::tuple<double, double, double, std::uint64_t>,
                    std::unique_ptr<optics::ScatteringTable>>
        tables;
    std::lock_guard lock(mutex);
    auto& slot = tables[{albedo, g, tauMax, photons}];
    if (!slot) {
        optics::ScatteringTableParams p;
        p.albedo = albedo;
        p.phase = std::make_shared<optics::HenyeyGreenstein>(g);
        p.grid = {.tauCount = 101, .tauMin = 0.0, .tauMax = tauMax, .muBins = 72};
        p.photons = photons;
        p.seed = 7;
        slot = std::make_unique<optics::ScatteringTable>(optics::computeScatteringTable(p));
    }
    return *slot;
}

std::unique_ptr<TestScene> makeScene(const volumes::Box& box, volumes::GridDims dims,
                                     const std::function<double(glm::dvec3)>& dust,
                                     const std::vector<TestStar>& stars, double albedo, double g,
                                     int levels, double tableTauMax, std::uint64_t tablePhotons) {
    const volumes::MemoryBudget budget = volumes::MemoryBudget::system();
    volumes::DustGrid grid(dims, box, budget, "test dust");
    for (int k = 0; k < dims.nz; ++k)
        for (int j = 0; j < dims.ny; ++j)
            for (int i = 0; i < dims.nx; ++i) grid.at(i, j, k) = float(dust(grid.voxelCenter(i, j, k)));
    auto t = std::make_unique<TestScene>();
    t->pyramid = std::make_unique<volumes::DustPyramid>(grid, levels, budget);
    t->scene.dust = t->pyramid.get();
    for (const TestStar& s : stars) {
        t->illumination.push_back(std::make_unique<volumes::StarIllumination>(*t->pyramid, s.position, budget));
        t->scene.stars.push_back({s.position, s.luminosity, t->illumination.back().get()});
    }
    t->scene.optics.albedo = albedo;
    t->scene.optics.extinctionRatio = optics::channelExtinctionRatios(3.1);
    t->scene.optics.table = &testTable(albedo, g, tableTauMax, tablePhotons);
    return t;
}

}  // namespace dustdome::render::testing
