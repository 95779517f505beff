#pragma once
// What the GPU ray-caster and the CPU reference share of the lit volume (issue 19; DESIGN.md
// "Where the model is evaluated"): the single-scattered source J baked at the voxel centres of a
// level for one pass of stars and one camera position, stored as half floats with a scale each
// for J and σ, and the blocks where a pass's stars' exact zones reach. Internal to core/render.
#include "dustdome/render/render_scene.h"

#include <algorithm>
#include <cstdint>
#include <vector>

namespace dustdome::render {

// Stars of one pass: [first, first + count) of RenderScene::stars.
struct StarPass {
    int first = 0, count = 0;
};

// The lit volume stores log Ĵ − logScale (Ĵ = J / σ, the source per unit of dust; bake.comp) and
// σ / sigma: logScale is the log of the largest Ĵ the bake can produce, so that the stored values
// are at most 0, where half floats are most precise; sigma puts the densest voxel at
// k_litHalfRange.
struct LitScales {
    float logScale = 0.0f;
    float sigma = 1.0f;
};
// maxTableRatio: the largest T/τ_V of the table the bake reads (any channel and row, τ_V ≥ half a
// row); maxDust: the level's densest voxel (grid values, before the density scale).
LitScales litScales(const RenderScene& scene, int level, StarPass pass, double maxTableRatio, double maxDust);

// The march's occupancy (r of march.comp's u_occupancy): the densest voxel of each block of k³
// voxels, dilated by one voxel on every side, because trilinear sampling within a block reads the
// neighbouring block's edge voxels; then the densest of each block's 3³ neighbourhood, because
// the march tests a chunk of samples shorter than a block edge at its first sample only. A chunk
// whose block is 0 here has no dust; one whose block is denser than k_litDenseVoxelDepth a voxel
// takes the exact term (march.comp, and the CPU reference likewise).
volumes::DustGrid occupancyGrid(const volumes::DustGrid& dust, int k);

// The radius of a star's exact zone at a level, and the camera's (pc).
double litStarZone(const volumes::DustGrid& level);
double litCameraZone(const volumes::DustGrid& level);
// The occupancy (grid values, before the density scale) above which a chunk of samples is exact:
// k_litDenseVoxelDepth as a V-band τ_sct per voxel of the level.
double litDenseDust(const RenderScene& scene, int level);

// A pass's bit in exactZoneBlocks (march.comp's u_passBit). The bits travel in a float texel, exact
// up to 2^24: passes from 23 on share bit 23 (they then test their samples more often than needed,
// never less).
inline std::uint32_t litPassBit(int pass) { return 1u << std::min(pass, 23); }

// For each block of blockEdge³ voxels of `level` (x fastest), bit p set when an exact zone of a
// star of pass p (starsPerPass stars a pass) reaches the block's 3³ block neighbourhood: the
// march tests its samples against the zones only in such chunks (march.comp; a chunk of samples
// stays within that neighbourhood of its first sample's block).
std::vector<std::uint32_t> exactZoneBlocks(const volumes::DustGrid& level, int blockEdge,
                                           const std::vector<RenderStar>& stars, int starsPerPass);

}  // namespace dustdome::render
