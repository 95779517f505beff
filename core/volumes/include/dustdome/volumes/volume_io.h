#pragma once
// The volume files users bring and dustdome writes (docs/volumes.md describes them):
//  - OpenVDB (.vdb), as Houdini, Blender and EmberGen write them: the float grid `density` is the
//    dust (V-band scattering depth per parsec once placed); `emission` (float or vec3s) and `Cd`
//    (vec3s colour) give the RGB emission where present: emission * Cd when both are there,
//    either alone otherwise. Grids must have axis-aligned (scale and translate) transforms.
//  - raw float32 (little-endian, x fastest) with a JSON sidecar giving the dimensions and the box.
// Every value is checked: NaN, infinite and negative values are refused with their count and the
// first voxel. Files are written atomically (base/atomic_file.h).
#include "dustdome/volumes/grid.h"

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace dustdome::volumes {

struct Volume {
    DustGrid dust;
    std::optional<EmissionGrid> emission;  // same dims and box as dust
};

struct VolumeReadOptions {
    // Place the volume in this box instead of where the file's transform puts it (the file's
    // units are then irrelevant; the values are taken as per parsec in the box).
    std::optional<Box> box;
    MemoryBudget budget = MemoryBudget::system();
};

// By extension: .vdb, or .json (the sidecar) / .raw (the sidecar is the .json beside it).
Volume readVolume(const std::filesystem::path& path, const VolumeReadOptions& options = {});

// The dims of a volume file and whether it has emission, from its header or sidecar alone (no
// voxels read), for planning a render's memory (sequence/frames.h). Throws dustdome::Error as
// readVolume does for a bad sidecar or a corrupt VDB header. A VDB that records no size (neither
// dustdome's dims nor OpenVDB's file_bbox metadata) gives nothing: its size is known only once
// it is read, and readVolume checks it against the budget then.
struct VolumeShape {
    GridDims dims;
    bool emission = false;
};
std::optional<VolumeShape> probeVolume(const std::filesystem::path& path);
VolumeShape probeRawVolume(const std::filesystem::path& path);
std::optional<VolumeShape> probeVdb(const std::filesystem::path& path);
void writeVolume(const std::filesystem::path& path, const Volume& volume);

// OpenVDB (vdb_io.cpp, the only translation unit that includes OpenVDB).
Volume readVdb(const std::filesystem::path& path, const VolumeReadOptions& options = {});
void writeVdb(const std::filesystem::path& path, const Volume& volume);

// Writes arbitrary named grids (for inspecting intermediate grids, such as illumination depths,
// in Houdini or Blender). With dustdomeMetadata = false the file is what a third-party tool
// writes: zero voxels become inactive background and no dustdome metadata is stored, so a reader
// sees the active voxels' bounding box. Grids must share dims and box.
struct VdbGridRef {
    std::string name;
    const Grid<float>* scalar = nullptr;      // written as a float grid, or
    const Grid<glm::vec3>* vector = nullptr;  // as a vec3s grid
};
void writeVdbGrids(const std::filesystem::path& path, const std::vector<VdbGridRef>& grids,
                   bool dustdomeMetadata);

// Raw float32 + JSON sidecar. `path` is the sidecar (X.json) or the density file (X.raw); the
// density is X.raw, the emission (3 floats per voxel, RGB) X.emission.raw.
Volume readRawVolume(const std::filesystem::path& path, const VolumeReadOptions& options = {});
void writeRawVolume(const std::filesystem::path& path, const Volume& volume);

// Throw dustdome::Error "<where>: 3 voxels are NaN or infinite, the first at voxel (1, 2, 3)" or
// "<where>: 5 voxels are negative, the first -0.25 at voxel (0, 0, 7)"; `where` names the file
// and grid, e.g. "nebula.vdb: grid 'density'".
void validateDust(const DustGrid& grid, const std::string& where);
void validateEmission(const EmissionGrid& grid, const std::string& where);

}  // namespace dustdome::volumes
