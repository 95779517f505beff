#pragma once
// What the ray-caster needs for one frame (paper 000 sections 4-5, DESIGN.md "Physics notes"),
// independent of show files: the dust pyramid, each star's depth grids, emission, the optics and
// the stars' fluxes. The frame pipeline fills it from the evaluated scene; tests build it
// directly. Nothing here is owned: the prepared volumes and tables outlive the frame.
#include "dustdome/image/exr.h"
#include "dustdome/optics/bands.h"
#include "dustdome/optics/scattering_table.h"
#include "dustdome/volumes/grid.h"
#include "dustdome/volumes/illumination.h"
#include "dustdome/volumes/pyramid.h"

#include <glm/vec3.hpp>

#include <optional>
#include <vector>

namespace dustdome::render {

struct ChannelTable;
struct MultipleScattering;

struct RenderStar {
    glm::dvec3 position{0.0};  // world, pc
    // Φ_c: the star's luminosity per channel (optics::starChannelLuminosity), so that the flux at
    // distance r is Φ_c / (4π r²) before extinction (paper 000 eq. 2).
    optics::Rgb luminosity{1.0, 1.0, 1.0};
    // The V-band depth from this star to every voxel, per pyramid level (DESIGN.md
    // "Illumination"); levels must match the pyramid's.
    const volumes::StarIllumination* illumination = nullptr;
};

struct RenderOptics {
    double albedo = 0.6;  // a: τ_opt = τ_sct / a (paper 000 sections 3.1, 4)
    // k_c = A_c / A_V (optics::channelExtinctionRatios): per-channel depth = k_c · V-band depth.
    optics::Rgb extinctionRatio{0.748, 1.0, 1.324};
    double densityScale = 1.0;  // multiplies every dust depth (grids and star depths)
    // A constant V-band optical depth of interstellar dust between the camera and everything it
    // sees (paper 000 section 5: "initialized ... to a fixed offset").
    double interstellarDepthV = 0.0;
    // Multiplies the emission grid per channel (a show's emission strength times its tint).
    optics::Rgb emissionScale{1.0, 1.0, 1.0};
    // The table S(τ_sct, μ) for this albedo and phase function.
    const optics::ScatteringTable* table = nullptr;
    // For tests: the CPU reference reads S(k_c τ_V, μ) from this resampled table (the GPU's,
    // GpuRenderer::channelTable) instead of table->lookup, so that a GPU/CPU comparison checks
    // the kernel apart from the GPU's table resampling, whose error is bounded on its own
    // (ChannelTable::maxError). Null: the exact table. The GPU ignores it.
    const ChannelTable* channelTable = nullptr;
};

struct RenderScene {
    const volumes::DustPyramid* dust = nullptr;          // level 0 is the full-resolution dust
    const volumes::EmissionGrid* emission = nullptr;     // optional: radiance per pc per channel
    std::vector<RenderStar> stars;
    RenderOptics optics;
    // Optional: what lies beyond the nebula (a star-field photograph, as paper 000 composites in
    // its Fig. 8), an equirectangular image of radiance in the working space (channels R, G, B):
    // column u = 0.5 + atan2(x, -z)/(2π) (the centre column looks along world -Z), row
    // v = acos(y)/π from the zenith (+Y) at the top. Seen through the dust, extincted per channel.
    const image::Image* background = nullptr;
    // The background's values times this where it is composited (scene_preparer.h).
    double backgroundGain = 1.0;
    // Optional: the light scattered more than once, in object space (multiple_scattering.h),
    // computed for these stars, dust and optics. The march adds its source to the voxel table's;
    // null: single scattering (and whatever the multires levels add, paper 000 section 4.2).
    const MultipleScattering* multipleScattering = nullptr;

    // Throws dustdome::Error when something is missing or inconsistent (level counts, albedo).
    void validate() const;
};

// The quality knobs (issue 6 item 8).
struct MarchSettings {
    double stepVoxels = 0.5;  // ray-march step relative to the current level's voxel edge
    // Rays stop once every channel's transmittance is below this. What is dropped is at most
    // this fraction of the brightest radiance the rest of the ray could deliver unattenuated.
    double minTransmittance = 1e-4;
    int multiresLevels = 0;  // wide-range multiple scattering levels (paper 000 section 4.2); 0: off
    bool drawStars = true;   // stars as point sources (render/star_image.h)
    // Each pixel's march steps shifted by a fixed per-pixel fraction of a step (the R2 dither,
    // march_shared.glsl rayJitter) instead of its samples at the midpoints from the box's entry:
    // fine noise instead of the fixed step's arcs and streaks (issue 19 item 6; docs/rendering.md
    // "Banding"). Only where no multires level is combined (jittersLevel).
    bool jitter = true;
    // The single-scattered source per ray sample (paper 000 section 5's kernel) instead of the
    // lit volume baked at the voxel centres for the camera's position (DESIGN.md "Where the model
    // is evaluated"; docs/rendering.md "The lit volume"): the reference of the lit volume's error.
    bool exactSource = false;
    // The lit volume's exact zones in level-0 voxel edges, around each star and the camera; unset:
    // k_litStarZoneVoxels and k_litCameraZoneVoxels (march_shared.glsl). For measurement
    // (`dustdome bench lit-zones`; docs/rendering.md "The lit volume").
    std::optional<double> litStarZoneVoxels, litCameraZoneVoxels;
    // A floor on a star's distance when the camera passes through it (pc), so its flux stays
    // finite: 1e-3 pc is about 200 au.
    double minStarDistance = 1e-3;
};

// Whether level `level` of a render jitters its samples (MarchSettings::jitter): only a render
// without multires levels. Their combination adds the positive part of each level's image less
// the finer one's, downsampled (paper 000 section 4.2), so the jitter's noise in those
// differences, rectified, adds light, even with level 0 alone jittered (measured on branch jit2:
// tau 10 clumpy inside, preview, R 28% -> 50%; docs/rendering.md "Banding"). The object-space
// multiple scattering and the path tracer take no levels: their frames jitter at every preset.
inline bool jittersLevel(const MarchSettings& s, int level) {
    return s.jitter && s.multiresLevels == 0 && level == 0;
}

}  // namespace dustdome::render
