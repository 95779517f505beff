#include "dustdome/farm/resources.h"

#include "dustdome/fisheye/domemaster.h"
#include "dustdome/volumes/generator.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace dustdome::farm {

namespace {
constexpr double k_mib = 1024.0 * 1024.0;

std::uint64_t roundUp(double v, std::uint64_t step) {
    return std::max<std::uint64_t>(step, std::uint64_t(std::ceil(v / double(step))) * step);
}

// Seconds per 1024² domemaster frame with one star and a 128³ grid, per quality preset: the
// default show's median frame time from `dustdome render` on the 2-core llvmpipe machine of
// docs/performance.md while it was shared and loaded (draft 6.2 s, preview 12.1 s, 2026-12-14);
// final is an allowance of 5x preview.
double secondsPerReferenceFrame(scene::QualityPreset q) {
    switch (q) {
        case scene::QualityPreset::Draft:
            return 6.0;
        case scene::QualityPreset::Preview:
            return 12.0;
        case scene::QualityPreset::Final:
            return 60.0;
        case scene::QualityPreset::Reference:
            return 3600.0;  // the path tracer to its noise target: an allowance, not measured
    }
    return 60.0;
}

std::string mib(double bytes) {
    char b[32];
    std::snprintf(b, sizeof b, "%.1f MiB", bytes / k_mib);
    return b;
}
}  // namespace

ResourceEstimate estimateResources(const scene::SceneState& state, std::int64_t framesPerChunk,
                                   std::uint64_t volumeFileBytes) {
    const fisheye::DomemasterSpec dome{state.dome.size, state.dome.fovDeg, state.dome.tiltDeg};
    const double n = state.dome.size;
    const double w = fisheye::fullResolutionFaceSize(dome);
    const double stars = double(std::max<std::size_t>(1, state.stars.size()));
    double voxels = 0.0, longestEdge = 128.0;
    const scene::DustSource& dust = state.nebula.dust;
    if (dust.kind == scene::VolumeSourceKind::Generator) {
        const volumes::GridDims d =
            volumes::generatorDims(dust.generator, volumes::Box{dust.box.origin, dust.box.size});
        voxels = double(d.voxelCount());
        longestEdge = std::max({d.nx, d.ny, d.nz});
    } else if (dust.kind == scene::VolumeSourceKind::File) {
        // A dense float32 grid is at least as large as its file (raw: equal; OpenVDB: sparse,
        // so this can underestimate a mostly empty volume: pass --mem then).
        voxels = double(volumeFileBytes) / 4.0;
        longestEdge = std::cbrt(voxels);
    }
    // Memory (docs/farm.md "Resources"): float32 density and one float32 depth grid per star
    // (DESIGN.md "Illumination"), each with its pyramid (8/7: the geometric series of 1/8 per
    // level, DESIGN.md "Multiple scattering"), twice (host copy and GL textures, which llvmpipe
    // keeps in host memory); the six cube faces (RGBA float32, host and GL, 4/3 for the multires
    // levels); the domemaster (RGBA float32, three copies: resampled, color-converted, encoded);
    // 256 MiB for the process itself (libraries, Mesa, OCIO, tables: `dustdome info` peaks at
    // 96 MiB). Times 1.5 for allocator slack, rounded up to 256 MiB.
    const double volumeBytes = 2.0 * 4.0 * voxels * (1.0 + stars) * 8.0 / 7.0;
    const double cubeBytes = 6.0 * w * w * 16.0 * 2.0 * 4.0 / 3.0;
    const double domeBytes = 3.0 * n * n * 16.0;
    const double baseBytes = 256.0 * k_mib;
    const double total = 1.5 * (volumeBytes + cubeBytes + domeBytes + baseBytes);

    ResourceEstimate e;
    e.memoryMiB = roundUp(total / k_mib, 256);
    // llvmpipe and the CPU stages use every core given; 4 is a common slice of a farm node.
    e.cpus = 4;
    // Time: rays scale with the pixels, samples per ray with the grid's edge, star terms with
    // the stars (paper 000 section 6: fps falls about as 1/stars); three times the estimate for
    // slower or shared nodes, plus 10 minutes for start-up, the volume and a first table.
    const double perFrame = secondsPerReferenceFrame(state.quality) * (n * n) / (1024.0 * 1024.0) *
                            std::max(1.0, longestEdge / 128.0) * (1.0 + 0.5 * (stars - 1.0));
    e.timeMinutes = int(roundUp(10.0 + 3.0 * double(framesPerChunk) * perFrame / 60.0, 5));
    char perFrameText[32];
    std::snprintf(perFrameText, sizeof perFrameText, "%.2f s", perFrame);
    e.explanation = "memory = 1.5 x (volumes " + mib(volumeBytes) + " + cube " + mib(cubeBytes) +
                    " + domemaster " + mib(domeBytes) +
                    " + 256 MiB process), rounded up to 256 MiB; time = 10 min + 3 x " +
                    std::to_string(framesPerChunk) + " frames x " + perFrameText +
                    ", rounded up to 5 min";
    return e;
}

std::string slurmTime(int minutes) {
    if (minutes < 60) return std::to_string(std::max(1, minutes));
    const int days = minutes / 1440, hours = (minutes % 1440) / 60, mins = minutes % 60;
    char buf[32];
    if (days > 0)
        std::snprintf(buf, sizeof buf, "%d-%02d:%02d:00", days, hours, mins);
    else
        std::snprintf(buf, sizeof buf, "%d:%02d:00", hours, mins);
    return buf;
}

}  // namespace dustdome::farm
