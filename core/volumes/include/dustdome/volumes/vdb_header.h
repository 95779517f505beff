#pragma once
// The structure of an OpenVDB file, checked by dustdome's own code before OpenVDB reads it
// (issue 18): the header, the grid descriptors with their byte offsets, and each grid's metadata.
// Offsets past the end of the file (a truncated download), counts and string lengths larger
// than the file, and dimensions that overflow are refused here with the file's name, in time
// proportional to the header, never to the voxels. What cannot be checked this way (the
// compressed voxel data) is read by OpenVDB in a contained child process (vdb_io.cpp).
//
// The layout, as OpenVDB 10's io::File writes it (openvdb/io/Archive.cc, File.cc,
// GridDescriptor.cc, MetaMap.cc; all integers little-endian):
//   int64 magic 0x56444220, uint32 file version, uint32 library major, minor, uint8 has grid
//   offsets, [uint8 compressed: file versions 220-221], 36 bytes of UUID, the file's MetaMap,
//   int32 grid count, then per grid: string unique name, string type, string instance parent,
//   int64 grid, block and end offsets, and at the grid offset [uint32 compression: file
//   version >= 222], the grid's MetaMap, transform, topology and (from the block offset) data.
//   A string is a uint32 length and its bytes; a MetaMap is a uint32 count of (string name,
//   string type, uint32 size, size bytes) entries.
#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace dustdome::volumes {

struct VdbGridHeader {
    std::string name;  // without OpenVDB's uniqueness suffix ("density", not "density\x1e1")
    std::string type;  // OpenVDB's tree type, "Tree_float_5_4_3"
    std::int64_t gridOffset = 0, blockOffset = 0, endOffset = 0;
    // From the grid's metadata: dustdome's dims, and the active-voxel bounding box that OpenVDB
    // records when it writes a file (file_bbox_min, file_bbox_max), as written (unchecked).
    std::optional<std::array<std::int64_t, 3>> dustdomeDims;
    std::optional<std::array<std::int64_t, 3>> bboxMin, bboxMax;
};

struct VdbFileHeader {
    std::uint32_t fileVersion = 0;
    bool hasGridOffsets = true;  // false: a stream written without offsets; grids not listed
    std::vector<VdbGridHeader> grids;
};

// The file versions dustdome reads: OpenVDB 10 refuses files older than 221 and knows none
// newer than 224.
inline constexpr std::uint32_t k_minVdbFileVersion = 221;
inline constexpr std::uint32_t k_maxVdbFileVersion = 224;

// Throws dustdome::Error "<file>: not a readable OpenVDB file (...)" or "<file>: truncated: ..."
// naming what is wrong.
VdbFileHeader readVdbHeader(const std::filesystem::path& file);
// The same for bytes in memory; `file` names them in messages (fuzzing, tests).
VdbFileHeader parseVdbHeader(std::string_view bytes, const std::string& file);

}  // namespace dustdome::volumes
