#pragma once
// Automatic quality choices from the scene (issue 10 item 3), measured in docs/accuracy.md.
//
// Wide-range multiple scattering (paper 000 section 4.2): multires level i re-renders the dust
// averaged over 2^i voxels and adds the positive part of the difference. For a voxel of small
// scattering depth τ the table is linear in τ (S → τ p/2π, DESIGN.md "Table normalization"), so
// a coarse voxel scatters exactly what the fine ones it averages do and the level adds nothing but
// the rectified resampling differences of clumpy dust (spurious light, paper 000 section 4.2).
// Light scattered more than once inside a voxel is a fraction of about its scattering depth
// τ_sct,i = k_c σ l_i (the extinction optical depth times the albedo), so a level is worth
// rendering only where that depth, weighted by where the light is scattered, reaches a threshold.
//
// The second condition is measured, not derived (docs/accuracy.md): a coarse level averages the
// dust around a star into voxels 2^i times larger, and the star's flux (3/R² within the voxel
// sphere) is spread over them. Paper 000 section 4.2 warns that this brightens the image
// spuriously; the reference shows by how much: with the camera 0.22 pc from the star inside a
// nebula (32³ voxels over 2 pc), level 2 (0.25 pc voxels) adds 40-60% display error and level 3
// 80-130%, at every density, while level 1 (0.125 pc) helps or is neutral. So a level is kept only
// while the camera is at least k_multiresStarClearance of the level's voxel edges from every star.
#include "dustdome/render/render_scene.h"
#include "dustdome/scene/scene.h"

#include <glm/vec3.hpp>

namespace dustdome::render {

// Optical-depth statistics of one pyramid level, in the bluest channel (the largest k_c) with the
// density scale applied.
struct LevelDepthStats {
    double voxelLength = 0.0;          // pc
    double meanVoxelDepth = 0.0;       // mean per-voxel scattering depth k σ l over all voxels
    double weightedVoxelDepth = 0.0;   // Σ τ² / Σ τ: the depth of the voxels that scatter the light
    double maxVoxelDepth = 0.0;
};
LevelDepthStats levelDepthStats(const volumes::DustGrid& level, const RenderOptics& optics);

// The weighted voxel scattering depth at which a level starts to matter. Measured
// (docs/accuracy.md, "Automatic multires levels"): below it a level changes the image by less
// than ~1% relative RMS (and clumpy dust gets worse, not better, with it).
inline constexpr double k_multiresDepthThreshold = 0.05;

// The camera's distance to every star, in voxel edges of a level, below which the level is
// dropped (measured, docs/accuracy.md: 1.8 edges was good, 0.9 was not).
inline constexpr double k_multiresStarClearance = 1.0;

// The multires levels worth rendering for a camera at `camera`, at most maxLevels (and the
// pyramid's levels − 1): levels i = 1, 2, ... while the weighted voxel depth reaches
// `depthThreshold` and the camera is starClearance voxel edges of level i or more from every
// star. Levels are taken from 1 up without gaps (each level's image is combined with the one
// below it).
int recommendedMultiresLevels(const RenderScene& scene, const glm::dvec3& camera, int maxLevels,
                              double depthThreshold = k_multiresDepthThreshold,
                              double starClearance = k_multiresStarClearance);

// A preset's settings with the multires levels lowered to what the scene and the camera need
// (never raised); none when the scene carries the object-space multiple scattering
// (RenderScene::multipleScattering), which holds every order already.
MarchSettings autoMarchSettings(const MarchSettings& preset, const RenderScene& scene,
                                const glm::dvec3& camera);

// The march settings of a frame: the preset's (presetSettings) with the automatic multires rule
// above applied for this scene and camera. The one place that decides a frame's settings: the
// frame pipeline (sequence::FrameRenderer), the accuracy report and the benches call it.
MarchSettings frameMarchSettings(scene::QualityPreset preset, const RenderScene& scene,
                                 const glm::dvec3& camera);

// Rays a frame casts for a view of width x height with `levels` multires levels: the level
// images are ceil(W/2^i) x ceil(H/2^i) (combineMultires). The saving of a lower level count.
long long multiresRayCount(int width, int height, int levels);

}  // namespace dustdome::render
