#pragma once
// What the GPU ray-caster and the CPU reference share of the lit volume (issue 19; DESIGN.md
// "Where the model is evaluated"; the GLSL side is shaders/render/bake.comp and march.comp): the
// single-scattered source baked at the voxel centres of level 0 for one pass of stars and one
// camera position, stored as float32, log Ĵ' − logScale and σ. Internal to core/render.
#include "dustdome/render/render_scene.h"

#include <array>

namespace dustdome::render {

struct ChannelTable;

// Stars of one pass: [first, first + count) of RenderScene::stars.
struct StarPass {
    int first = 0, count = 0;
};

// logScale is the log of the largest Ĵ' the bake can produce: the stored values are at most 0,
// and k_litLogFloor below it is black in any exposure.
struct LitScales {
    float logScale = 0.0f;
};
// maxStoredRatio: the largest T/τ_V · (1 + β k_c τ_V) of the table the bake reads (any channel and
// row). The first pass of a scene with multiple scattering holds its source too (bake.comp), whose
// bound needs the table's saturation slope beta and the march's step (pc).
LitScales litScales(const RenderScene& scene, int level, StarPass pass, double maxStoredRatio, double beta,
                    double step);

// The largest T_c(τ_V, μ)/τ_V · (1 + β k_c τ_V) of the GPU's resampled table or of the exact one
// (T_c(τ_V) = S(k_c τ_V)), over every channel and row with τ > 0: the bake's largest stored ratio.
double maxStoredRatio(const ChannelTable& table, double beta, const std::array<double, 3>& k);
double maxStoredRatio(const optics::ScatteringTable& table, double beta, const std::array<double, 3>& k);

// β of march_shared.glsl's litSaturation for a table: S(τ)/τ ≈ (S/τ)_thin / (1 + β τ), S the
// table's scattered fraction (its μ-average), fitted in log over its rows by least squares.
double litSaturationSlope(const optics::ScatteringTable& table);

// The radius of a star's exact zone at a level, and the camera's (pc).
double litStarZone(const volumes::DustGrid& level, const MarchSettings& settings);
double litCameraZone(const volumes::DustGrid& level, const MarchSettings& settings);

// The march's occupancy (march.comp's u_occupancy): the densest voxel of each block of k³
// voxels, dilated by one voxel on every side, because trilinear sampling within a block reads the
// neighbouring block's edge voxels; then the densest of each block's 3³ neighbourhood, because
// the march tests a chunk of samples shorter than a block edge at its first sample only.
volumes::DustGrid occupancyGrid(const volumes::DustGrid& dust, int k);

}  // namespace dustdome::render
