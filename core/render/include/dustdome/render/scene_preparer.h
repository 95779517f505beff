#pragma once
// From the evaluated scene state (core/scene, filled by the timeline) to what the ray-caster
// reads, recomputing between frames only what changed (issue 7 item 5): camera motion, star
// colour and luminosity, R_V, albedo, density and density scale, emission strength recompute
// nothing here; a moved star recomputes its depths; reshaped dust rebuilds the volume, its
// pyramid and every star's depths; a new albedo or g interpolates a table from the cached lattice
// (optics::AnimatedScatteringTables).
#include "dustdome/optics/animated_tables.h"
#include "dustdome/optics/table_cache.h"
#include "dustdome/render/multiple_scattering.h"
#include "dustdome/render/render_scene.h"
#include "dustdome/render/view.h"
#include "dustdome/scene/scene.h"

#include <map>
#include <memory>
#include <optional>

namespace dustdome::render {

// What each quality preset means for the ray march. Their measured cost and error are in
// docs/rendering.md ("Quality presets"), docs/accuracy.md and docs/performance.md.
MarchSettings presetSettings(scene::QualityPreset preset);
// What each preset asks of the object-space multiple scattering (multiple_scattering.h), chosen
// by measurement on the uniform sphere (docs/accuracy.md "Multiple scattering").
MultipleScatteringParams multipleScatteringParams(scene::QualityPreset preset);

struct PrepareStats {
    int dustBuilds = 0;          // volume generated or read, pyramid built
    int emissionBuilds = 0;
    int illuminationBuilds = 0;  // per star
    int tableBuilds = 0;         // tables produced (interpolated or loaded)
    int backgroundLoads = 0;     // background image read (file, exposure or rotation changed)
    // Object-space multiple scattering solved: frames that traced photons for at least one star
    // (the dust, a star's position or photons, the optics or the preset changed; never the camera).
    int multipleScatteringSolves = 0;
    int multipleScatteringStarSolves = 0;  // stars traced, in all
    // The stars' solutions summed with their luminosities (a solve, or only a star's luminosity
    // or colour changed: multiple_scattering.h combineMultipleScattering).
    int multipleScatteringSums = 0;
};

class ScenePreparer {
public:
    // pyramidLevels: levels kept for multires (level 0 included); the cache holds the tables,
    // computed with tableParams' grid, photons and seed (albedo and phase come from the scene).
    ScenePreparer(optics::ScatteringTableCache& cache, int pyramidLevels = 4,
                  optics::ScatteringTableParams tableParams = {},
                  volumes::MemoryBudget budget = volumes::MemoryBudget::system());
    ~ScenePreparer();

    // The render scene for this state; valid until the next call. Throws dustdome::Error for
    // unreadable volume files, bad optics, ... quality: the preset the frame is rendered at, when
    // not the state's (a command's --quality), for what the preset asks of the multiple
    // scattering (multipleScatteringParams).
    const RenderScene& prepare(const scene::SceneState& state,
                               std::optional<scene::QualityPreset> quality = std::nullopt);

    const PrepareStats& stats() const { return m_stats; }

private:
    struct Impl;
    std::unique_ptr<Impl> m_impl;
    PrepareStats m_stats;
};

RenderCamera renderCamera(const scene::Camera& camera);

// The background of a show (scene::Background) as RenderScene::background wants it: R, G, B
// radiance in the working space. EXR values are taken as working-space radiance; 8/16-bit PNG and
// TIFF values are decoded with the sRGB transfer function (IEC 61966-2-1) and their primaries
// taken as the working space's. Grey images give R = G = B; alpha is dropped. Then turned about
// +Y by rotationDeg (a circular shift of the columns, linear between two); the exposures are
// RenderScene::backgroundGain, 2^(background.exposure − the camera's applied exposure). Throws
// dustdome::Error naming the file when it cannot be read or has no colour.
image::Image loadBackground(const scene::Background& background);

}  // namespace dustdome::render
