#pragma once
// The reference's per-channel medium, worked out once for its two executions (path_tracer.cpp on
// the CPU, gl_path_tracer.cpp's path_trace.comp on the GL), so that the two cannot drift apart.
#include "dustdome/optics/bands.h"
#include "dustdome/render/render_scene.h"
#include "dustdome/volumes/grid.h"

#include <array>

namespace dustdome::accuracy::detail {

// One channel of an RGB triple.
inline double channelOf(const optics::Rgb& v, int c) { return c == 0 ? v.r : (c == 1 ? v.g : v.b); }

struct MediumScales {
    std::array<double, 3> scale{};         // s_c = densityScale · k_c / a: σ_ext = s_c · dust(x)
    std::array<double, 3> majorant{};      // σ̄_c ≥ σ_ext everywhere in the bounds, with a floor
    std::array<double, 3> interstellar{};  // exp(−k_c τ_ISM)
    double albedo = 1.0;                   // the single-scattering albedo used, in [k_minAlbedo, 1]
    double extent = 1.0;                   // the bounds' longest edge
};

// The scales of `scene`'s level-0 dust over `bounds` (the dust's box, or its union with the
// emission's). Throws an Error naming the voxel where a depth is negative or not finite.
MediumScales mediumScales(const render::RenderScene& scene, const volumes::Box& bounds);

}  // namespace dustdome::accuracy::detail
