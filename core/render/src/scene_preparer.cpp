#include "dustdome/render/scene_preparer.h"

#include "dustdome/base/error.h"
#include "dustdome/base/hash.h"
#include "dustdome/optics/extinction.h"
#include "dustdome/optics/star_color.h"
#include "dustdome/volumes/generator.h"
#include "dustdome/image/display.h"
#include "dustdome/image/png.h"
#include "dustdome/image/tiff.h"
#include "dustdome/volumes/volume_io.h"

#include <glm/gtc/quaternion.hpp>

#include <algorithm>
#include <cctype>
#include <cmath>

namespace dustdome::render {

MarchSettings presetSettings(scene::QualityPreset preset) {
    MarchSettings s;
    switch (preset) {
        case scene::QualityPreset::Draft:
            s.stepVoxels = 1.0;  // the paper's voxel-length steps (section 5)
            s.minTransmittance = 1e-3;
            s.multiresLevels = 0;
            break;
        case scene::QualityPreset::Preview:
            s.stepVoxels = 1.0;  // step error 2.8% vs 1.8% at 0.5 voxel, under the model error (docs/accuracy.md)
            s.minTransmittance = 1e-4;
            s.multiresLevels = 1;
            break;
        case scene::QualityPreset::Final:
        case scene::QualityPreset::Reference:  // the march of the stars' transmittance, as final's
            s.stepVoxels = 0.25;
            s.minTransmittance = 1e-5;
            s.multiresLevels = 3;
            break;
    }
    return s;
}

MultipleScatteringParams multipleScatteringParams(scene::QualityPreset preset) {
    MultipleScatteringParams p;
    switch (preset) {
        case scene::QualityPreset::Draft:
            p.photons = 40000;
            p.maxGridEdge = 32;
            break;
        case scene::QualityPreset::Preview:
            p.photons = 100000;
            p.maxGridEdge = 32;
            break;
        case scene::QualityPreset::Final:
        case scene::QualityPreset::Reference:  // not solved: the path tracer takes every order
            p.photons = 400000;
            p.maxGridEdge = 64;
            break;
    }
    return p;
}

RenderCamera renderCamera(const scene::Camera& camera) {
    return {camera.position, glm::mat3_cast(glm::normalize(camera.orientation))};
}

namespace {
void addBox(StableHash& h, const scene::VolumeBox& b) {
    for (int a = 0; a < 3; ++a) h.add(b.origin[a]).add(b.size[a]);
}

std::uint64_t dustKey(const scene::DustSource& d, int levels) {
    StableHash h;
    h.add(int(d.kind)).add(levels);
    addBox(h, d.box);
    if (d.kind == scene::VolumeSourceKind::File) {
        h.add(d.file).add(d.grid);
    } else {
        const scene::DustGeneratorRecipe& r = d.generator;
        h.add(r.resolution).add(std::int64_t(r.seed));
        for (int a = 0; a < 3; ++a) h.add(r.center[a]).add(r.cloudDirection[a]);
        h.add(r.bubbleRadius).add(r.bubbleDensity).add(r.shellThickness).add(r.falloffLength);
        h.add(r.cloudDistance).add(r.cloudEdgeWidth).add(r.cloudDensity).add(r.noiseAmplitude);
        h.add(r.noiseFrequency).add(r.noiseOctaves).add(r.noisePersistence);
        for (int a = 0; a < 3; ++a) h.add(r.globuleCenter[a]);
        h.add(r.globuleRadius).add(r.globuleDensity).add(r.noiseRidge).add(r.noiseWarp);
        h.add(r.edgeFalloff);
    }
    return h.value();
}

volumes::Box toBox(const scene::VolumeBox& b) { return {b.origin, b.size}; }

}  // namespace

image::Image loadBackground(const scene::Background& bg) {
    const std::filesystem::path path(bg.file);
    std::string ext = path.extension().string();
    for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
    image::Image src;
    bool encoded = true;
    try {
        if (ext == ".exr") {
            src = image::readExr(path);
            encoded = false;
        } else if (ext == ".png") {
            src = image::readPng(path);
        } else if (ext == ".tif" || ext == ".tiff") {
            src = image::readTiff(path);
        } else {
            throw Error("background '" + bg.file + "': unknown image type '" + ext +
                        "' (EXR, PNG or TIFF)");
        }
    } catch (const Error& e) {
        const std::string what = e.what();
        if (what.find(bg.file) != std::string::npos) throw;
        throw Error("background '" + bg.file + "': " + what);
    }
    const auto r = src.channelIndex("R"), g = src.channelIndex("G"), b = src.channelIndex("B");
    const auto y = src.channelIndex("Y");
    if (!(r && g && b) && !y)
        throw Error("background '" + bg.file + "' has neither R, G, B nor Y channels");
    if (src.width < 2 || src.height < 2)
        throw Error("background '" + bg.file + "' is smaller than 2x2 pixels");
    const std::size_t ch[3] = {r ? *r : *y, g ? *g : *y, b ? *b : *y};
    // A turn by φ about +Y moves what was at longitude λ to λ + φ: column u = 0.5 + λ/2π
    // (docs/rendering.md, Background), so out(u) = src(u - φ/2π), wrapping.
    const double shift = bg.rotationDeg / 360.0 * src.width;
    image::Image out(src.width, src.height, {"R", "G", "B"});
    for (int row = 0; row < src.height; ++row)
        for (int x = 0; x < src.width; ++x) {
            const double sx = x - shift;
            const double fl = std::floor(sx);
            const double t = sx - fl;
            const long long w = src.width;
            const int x0 = int((static_cast<long long>(fl) % w + w) % w);
            const int x1 = (x0 + 1) % src.width;
            for (std::size_t c = 0; c < 3; ++c) {
                float v0 = src.at(x0, row, ch[c]), v1 = src.at(x1, row, ch[c]);
                if (encoded) {
                    v0 = float(image::srgbToLinear(v0));
                    v1 = float(image::srgbToLinear(v1));
                }
                out.at(x, row, c) = float((1.0 - t) * double(v0) + t * double(v1));
            }
        }
    return out;
}

struct ScenePreparer::Impl {
    optics::ScatteringTableCache& cache;
    int levels;
    volumes::MemoryBudget budget;
    optics::AnimatedScatteringTables tables;

    std::uint64_t dustKey = 0;
    std::unique_ptr<volumes::DustPyramid> pyramid;
    std::string emissionKey;
    std::unique_ptr<volumes::EmissionGrid> emission;
    // Star depths for the current dust, by exact position.
    std::map<std::array<double, 3>, std::unique_ptr<volumes::StarIllumination>> depths;
    double tableAlbedo = -1, tableG = -2;
    std::unique_ptr<optics::ScatteringTable> table;
    std::string backgroundKey;
    std::unique_ptr<image::Image> background;
    // The object-space multiple scattering: each star's solution for unit light, by the star's
    // index in the scene, with the key of what it depends on; and their sum with the stars'
    // luminosities, with its key.
    struct StarSolution {
        std::uint64_t key = 0;
        std::unique_ptr<MultipleScattering> solution;
    };
    std::vector<StarSolution> starMultiple;
    std::uint64_t multipleKey = 0;
    std::unique_ptr<MultipleScattering> multiple;
    RenderScene scene;

    Impl(optics::ScatteringTableCache& c, int l, optics::ScatteringTableParams p, volumes::MemoryBudget b)
        : cache(c), levels(l), budget(b), tables(c, std::move(p)) {}
};

ScenePreparer::ScenePreparer(optics::ScatteringTableCache& cache, int pyramidLevels,
                             optics::ScatteringTableParams tableParams, volumes::MemoryBudget budget)
    : m_impl(std::make_unique<Impl>(cache, pyramidLevels, std::move(tableParams), budget)) {}

ScenePreparer::~ScenePreparer() = default;

const RenderScene& ScenePreparer::prepare(const scene::SceneState& state,
                                          std::optional<scene::QualityPreset> quality) {
    Impl& m = *m_impl;
    const scene::Nebula& neb = state.nebula;

    // Dust: the grid holds τ_sct/pc at relative density 1; density and its scale are uniforms.
    const std::uint64_t key = dustKey(neb.dust, m.levels);
    if (!m.pyramid || key != m.dustKey) {
        const volumes::Box box = toBox(neb.dust.box);
        volumes::DustGrid grid;
        if (neb.dust.kind == scene::VolumeSourceKind::File) {
            volumes::VolumeReadOptions opt;
            opt.box = box;
            opt.budget = m.budget;
            grid = std::move(volumes::readVolume(neb.dust.file, opt).dust);
        } else {
            grid = volumes::generateNebula(neb.dust.generator, box, 1.0, m.budget);
        }
        const int levels = std::min(m.levels, volumes::maxPyramidLevels(grid.dims()));
        m.pyramid = std::make_unique<volumes::DustPyramid>(grid, levels, m.budget);
        m.depths.clear();
        m.dustKey = key;
        ++m_stats.dustBuilds;
    }

    // Emission: read when its file, grid or box change; strength and colour are uniforms.
    std::string ekey;
    if (neb.emission.kind == scene::VolumeSourceKind::File) {
        StableHash h;
        h.add(neb.emission.file).add(neb.emission.grid);
        addBox(h, neb.emission.box);  // the same file in another box is another grid
        ekey = h.hex();
    }
    if (ekey != m.emissionKey) {
        m.emission.reset();
        if (!ekey.empty()) {
            volumes::VolumeReadOptions opt;
            opt.box = toBox(neb.emission.box);
            opt.budget = m.budget;
            volumes::Volume v = volumes::readVolume(neb.emission.file, opt);
            if (!v.emission)
                throw Error("emission file '" + neb.emission.file + "' has no emission grid");
            m.emission = std::make_unique<volumes::EmissionGrid>(std::move(*v.emission));
            ++m_stats.emissionBuilds;
        }
        m.emissionKey = ekey;
    }

    // Stars: depths by position; keep only the stars of this frame.
    std::map<std::array<double, 3>, std::unique_ptr<volumes::StarIllumination>> kept;
    RenderScene& rs = m.scene;
    rs.stars.clear();
    for (const scene::Star& s : state.stars) {
        const std::array<double, 3> p{s.position.x, s.position.y, s.position.z};
        std::unique_ptr<volumes::StarIllumination>& slot = kept[p];  // shared by equal positions
        if (!slot) {
            const auto it = m.depths.find(p);
            if (it != m.depths.end()) {
                slot = std::move(it->second);
            } else {
                slot = std::make_unique<volumes::StarIllumination>(*m.pyramid, s.position, m.budget);
                ++m_stats.illuminationBuilds;
            }
        }
        optics::StarColorSpec spec;
        spec.luminosity = s.luminosity;
        if (s.colorMode == scene::StarColorMode::Rgb)
            spec.color = optics::Rgb{s.rgb.x, s.rgb.y, s.rgb.z};
        else
            spec.temperatureK = s.temperatureK;
        rs.stars.push_back({s.position, optics::starChannelLuminosity(spec), slot.get()});
    }
    m.depths = std::move(kept);

    // Optics: per-frame values, and a table only when albedo or g change.
    if (!m.table || neb.optics.albedo != m.tableAlbedo || neb.optics.g != m.tableG) {
        m.table = std::make_unique<optics::ScatteringTable>(m.tables.tableAt(neb.optics.albedo, neb.optics.g));
        m.tableAlbedo = neb.optics.albedo;
        m.tableG = neb.optics.g;
        ++m_stats.tableBuilds;
    }
    rs.dust = m.pyramid.get();
    rs.emission = m.emission.get();
    rs.optics.albedo = neb.optics.albedo;
    rs.optics.extinctionRatio = optics::channelExtinctionRatios(neb.optics.rv);
    rs.optics.densityScale = neb.dust.density * neb.dust.densityScale;
    rs.optics.interstellarDepthV = neb.interstellarExtinction;
    rs.optics.emissionScale = {neb.emission.strength * neb.emission.color.x,
                               neb.emission.strength * neb.emission.color.y,
                               neb.emission.strength * neb.emission.color.z};
    rs.optics.table = m.table.get();

    // Background: read when its file or rotation change (neither is animatable).
    const scene::Background& bg = state.background;
    const std::string bkey = bg.file.empty() ? std::string() : StableHash().add(bg.file).add(bg.rotationDeg).hex();
    if (bkey != m.backgroundKey) {
        m.background.reset();
        if (!bkey.empty()) {
            m.background = std::make_unique<image::Image>(loadBackground(bg));
            ++m_stats.backgroundLoads;
        }
        m.backgroundKey = bkey;
    }
    rs.background = m.background.get();

    // Multiple scattering in object space: solved again only when what it depends on changes,
    // never for the camera. Each star's solution for unit light depends on the dust, the optics
    // (albedo, g, R_V, the density scale: an animation of them costs a solve per frame), the
    // preset, the star's position and its photons (multipleScatteringBlocks); the scene's is their
    // sum with the stars' luminosities, so an animated luminosity or colour costs only the sum
    // (docs/performance.md "Multiple scattering").
    rs.multipleScattering = nullptr;
    const scene::QualityPreset preset = quality.value_or(state.quality);
    if (state.multipleScattering == scene::MultipleScattering::Object && !rs.stars.empty() &&
        preset != scene::QualityPreset::Reference) {
        const MultipleScatteringParams mp = multipleScatteringParams(preset);
        StableHash common;
        common.add(m.dustKey).add(rs.optics.albedo).add(neb.optics.g).add(rs.optics.densityScale);
        common.add(rs.optics.extinctionRatio.r).add(rs.optics.extinctionRatio.g).add(rs.optics.extinctionRatio.b);
        common.add(std::int64_t(mp.photons)).add(mp.maxGridEdge).add(std::int64_t(mp.seed));
        const std::vector<std::uint64_t> blocks = multipleScatteringBlocks(rs, mp);
        m.starMultiple.resize(rs.stars.size());
        std::vector<const MultipleScattering*> perStar(rs.stars.size(), nullptr);
        StableHash sumKey;
        bool solved = false;
        for (std::size_t s = 0; s < rs.stars.size(); ++s) {
            Impl::StarSolution& e = m.starMultiple[s];
            const RenderStar& st = rs.stars[s];
            if (blocks[s] == 0) {  // no light: nothing to trace, nothing to add
                e.solution.reset();
                sumKey.add(std::int64_t(-1));
                continue;
            }
            StableHash h;
            h.add(common.value()).add(std::int64_t(s)).add(std::int64_t(blocks[s]));
            h.add(st.position.x).add(st.position.y).add(st.position.z);
            if (!e.solution || e.key != h.value()) {
                const optics::HenyeyGreenstein phase(neb.optics.g);
                e.solution = std::make_unique<MultipleScattering>(
                    computeStarMultipleScattering(rs, s, blocks[s], phase, mp));
                e.key = h.value();
                ++m_stats.multipleScatteringStarSolves;
                solved = true;
            }
            perStar[s] = e.solution.get();
            sumKey.add(e.key).add(st.luminosity.r).add(st.luminosity.g).add(st.luminosity.b);
        }
        if (solved) ++m_stats.multipleScatteringSolves;
        sumKey.add(common.value());
        if (!m.multiple || sumKey.value() != m.multipleKey) {
            const bool lit =
                std::any_of(perStar.begin(), perStar.end(), [](const MultipleScattering* p) { return p != nullptr; });
            // No star with light: the zero solution on the tally grid (nothing traced), so that
            // the hierarchy's levels stay off as with any object-space solution.
            m.multiple = std::make_unique<MultipleScattering>(
                lit ? combineMultipleScattering(rs, perStar)
                    : computeMultipleScattering(rs, optics::HenyeyGreenstein(neb.optics.g), mp));
            m.multipleKey = sumKey.value();
            ++m_stats.multipleScatteringSums;
        }
        rs.multipleScattering = m.multiple.get();
    }
    // Shown on the display at its own values times 2^background.exposure whatever the camera's
    // exposure (docs/color.md "Exposure"): the camera's gain is undone here.
    rs.backgroundGain = std::exp2(bg.exposure - scene::appliedExposure(state.camera));
    rs.validate();
    return rs;
}

}  // namespace dustdome::render
