#pragma once
// OpenVDB files read in a contained child process (issue 18): the protocol between readVdb
// (vdb_read.cpp, which includes no OpenVDB header) and its child (vdb_io.cpp, the only
// translation unit that includes OpenVDB).
//
// OpenVDB's reader trusts its input: a file with 22 bytes cut corrupted the heap inside it
// (upstream bloscFromStream), and a corrupt tree can crash it, loop in it or make it allocate
// gigabytes. readVdbHeader() checks the structure first; the voxels, which only OpenVDB can
// decode, are read in a child process (base/contained.h) that sends the dense grids back through
// a pipe in chunks of k_vdbChunkVoxels, so that whatever happens there is this file's error and
// not the render's. The child does nothing that is unsafe after fork() in a process with
// threads: every OpenVDB call in it is serial (no TBB).
#include "dustdome/volumes/volume_io.h"

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>

namespace dustdome::volumes {

[[noreturn]] inline void badVdb(const std::filesystem::path& file, const std::string& what) {
    throw Error(file.string() + ": " + what);
}

inline constexpr std::uint32_t k_vdbReplyMagic = 0x44445652;
inline constexpr std::int32_t k_emissionGrid = 1, k_cdGrid = 2;  // VdbReply::emission
// The most voxels the child holds and sends at once: whole rows, or part of one.
inline constexpr std::int64_t k_vdbChunkVoxels = std::int64_t{1} << 20;

// The child's first message; then the density's voxels and the emission's (x fastest), or an
// error message of messageBytes.
struct VdbReply {
    std::uint32_t magic = k_vdbReplyMagic;
    std::int32_t ok = 0;  // 1: dims, box and the voxels follow; 0: an error message follows
    std::int32_t dims[3] = {0, 0, 0};
    double origin[3] = {0, 0, 0}, size[3] = {0, 0, 0};
    std::int32_t emission = 0;  // k_emissionGrid | k_cdGrid: the emission follows the density
    std::uint32_t messageBytes = 0;
};

// Refuses dims that are not positive or do not fit an int, and a volume over the budget, before
// anything is allocated for it (issue 18: dims overflowing GridDims::voxelCount() to 0 passed
// the budget and OpenVDB's copyToDense wrote through a null buffer). `source` says where the
// dims come from ("(its active voxels)").
GridDims checkedVdbDims(const std::filesystem::path& file, const std::array<std::int64_t, 3>& d,
                        bool emission, const MemoryBudget& budget, const std::string& source);

// The child's work (vdb_io.cpp): reads `path` with OpenVDB and writes the reply to `fd`.
// `memoryLimit` is its address-space limit, for the message when it runs out.
int readVdbInChild(const std::filesystem::path& path, const VolumeReadOptions& options,
                   std::uint64_t memoryLimit, int fd);

}  // namespace dustdome::volumes
