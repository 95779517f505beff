// Reading OpenVDB files: the parent's side (vdb_reader.h says how the work is split). No OpenVDB
// header here: this file is cheap to compile, also under the sanitizers (scripts/sanitize).
#include "dustdome/base/contained.h"
#include "dustdome/volumes/vdb_header.h"
#include "dustdome/volumes/volume_io.h"
#include "named_grid.h"
#include "vdb_reader.h"

#include <glm/vec3.hpp>

#include <algorithm>
#include <array>
#include <csignal>
#include <cstdio>
#include <limits>

namespace dustdome::volumes {
namespace {

// "4294967296x1x1": dims that may not fit GridDims' ints.
std::string dimsText(const std::array<std::int64_t, 3>& d) {
    return std::to_string(d[0]) + "x" + std::to_string(d[1]) + "x" + std::to_string(d[2]);
}

}  // namespace

GridDims checkedVdbDims(const std::filesystem::path& file, const std::array<std::int64_t, 3>& d,
                        bool emission, const MemoryBudget& budget, const std::string& source) {
    for (int a = 0; a < 3; ++a)
        if (d[std::size_t(a)] < 1 || d[std::size_t(a)] > std::numeric_limits<int>::max())
            badVdb(file, "grid 'density' " + source + " spans " + dimsText(d) +
                             " voxels; every edge must be 1 to " +
                             std::to_string(std::numeric_limits<int>::max()));
    const GridDims dims{int(d[0]), int(d[1]), int(d[2])};
    const std::size_t dust = dims.bytes(sizeof(float));
    const std::size_t light = emission ? dims.bytes(sizeof(glm::vec3)) : 0;
    budget.check(dust > SIZE_MAX - light ? SIZE_MAX : dust + light,
                 file.string() + ": volume (" + dims.str() + " float32" +
                     (emission ? " and 3 x float32 emission" : "") + ")");
    return dims;
}

namespace {

// The density's dims as the header records them (dustdome's metadata, else OpenVDB's active
// bounding box), checked against `budget`; nothing when it records none. A file may lie: what
// the child finds is checked again.
std::optional<GridDims> recordedDims(const std::filesystem::path& path, const VdbFileHeader& header,
                                     bool emission, const MemoryBudget& budget) {
    for (const VdbGridHeader& g : header.grids) {
        if (g.name != "density") continue;
        if (g.dustdomeDims)
            return checkedVdbDims(path, *g.dustdomeDims, emission, budget,
                                  "(dustdome_dims metadata)");
        if (g.bboxMin && g.bboxMax) {
            std::array<std::int64_t, 3> e{};
            for (std::size_t a = 0; a < 3; ++a) e[a] = (*g.bboxMax)[a] - (*g.bboxMin)[a] + 1;
            // An empty grid records an inverted box: the child says so in its own words.
            if (e[0] > 0 && e[1] > 0 && e[2] > 0)
                return checkedVdbDims(path, e, emission, budget, "(file_bbox metadata)");
        }
    }
    return std::nullopt;
}

bool hasEmissionGrid(const VdbFileHeader& header) {
    for (const VdbGridHeader& g : header.grids)
        if (g.name == "emission" || g.name == "Cd") return true;
    return false;
}

}  // namespace

std::optional<VolumeShape> probeVdb(const std::filesystem::path& path) {
    const VdbFileHeader header = readVdbHeader(path);
    const bool emission = hasEmissionGrid(header);
    // The budget is the caller's to check: here only the dims are wanted.
    const std::optional<GridDims> dims =
        recordedDims(path, header, emission, MemoryBudget(UINT64_MAX));
    if (!dims) return std::nullopt;
    return VolumeShape{*dims, emission};
}

Volume readVdb(const std::filesystem::path& path, const VolumeReadOptions& options) {
    // The structure first, by our own code: a truncated or corrupt header is refused here, and
    // the sizes it records are checked against the budget before OpenVDB sees the file.
    const VdbFileHeader header = readVdbHeader(path);
    recordedDims(path, header, hasEmissionGrid(header), options.budget);

    // The child's own limits. Memory: its tree, which a valid file cannot make much larger than
    // itself (OpenVDB compresses a 2 KiB leaf to no less than its 64-byte mask and a blosc
    // header, under 1/16), plus one chunk and the libraries' working space; a corrupt file that
    // asks for more (a 25 KiB file grew to 9 GB in 20 s) fails at once. Time: far more than a
    // valid file needs to be decoded, 0.5 s of CPU and 1 s per 32 MiB (OpenVDB reads 100 MB in
    // about 1 s on the 2-core test machine); readInChild adds the time to copy the voxels once
    // it knows how many. A corrupt 25 KiB file looped in OpenVDB's reader until stopped. The
    // floor was 0.25 s: the memory bomb fixture's child, faulting in its 285.6 MiB, uses about
    // 0.2 s of CPU, and beside another test of the suite its CPU limit fired before its memory
    // limit (2 of 3 suite runs, 2026-12-18); 0.5 s still refuses a loop within issue 18's 1 s.
    std::error_code ec;
    const std::uint64_t fileBytes = std::filesystem::file_size(path, ec);
    const std::uint64_t childMemory =
        std::min(options.budget.bytes(), (std::uint64_t{256} << 20) + 64 * fileBytes +
                                             std::uint64_t(k_vdbChunkVoxels) * 28);
    const double childSeconds = 0.5 + double(fileBytes) / double(std::uint64_t{32} << 20);
    ContainedTask child([&](int fd) { return readVdbInChild(path, options, childMemory, fd); },
                        childMemory, childSeconds, /*silent=*/true);
    // How the child ended, in words that do not depend on the heap it inherited: a corrupt
    // file's damage ends OpenVDB's reader with SIGSEGV or SIGABRT as the layout falls.
    auto crashed = [&](const std::string& how) {
        char seconds[32];
        std::snprintf(seconds, sizeof seconds, "%.2f", childSeconds);
        badVdb(path, std::string("OpenVDB's reader ") +
                         (child.signal() == SIGPROF ? std::string("took more than the ") + seconds +
                                                          " s of CPU time a file of its size needs"
                          : child.signal() != 0 ? std::string("crashed on it")
                          : how.empty()         ? std::string("stopped sending")
                                                : how) +
                         ": the file is corrupt");
    };
    VdbReply r;
    if (!child.read(&r, sizeof r) || r.magic != k_vdbReplyMagic) crashed(child.wait());
    if (!r.ok) {
        std::string message(r.messageBytes, '\0');
        if (!child.read(message.data(), message.size())) crashed(child.wait());
        child.wait();
        throw Error(message);
    }
    const bool hasEmission = r.emission != 0;
    const GridDims dims = checkedVdbDims(path, {r.dims[0], r.dims[1], r.dims[2]}, hasEmission,
                                         options.budget, "(as read)");
    const Box box{{r.origin[0], r.origin[1], r.origin[2]}, {r.size[0], r.size[1], r.size[2]}};
    Volume v;
    v.dust = gridForFile<DustGrid>(path, dims, box, options.budget, "density");
    if (!child.read(v.dust.values().data(), v.dust.values().size() * sizeof(float)))
        crashed(child.wait());
    if (hasEmission) {
        v.emission = gridForFile<EmissionGrid>(path, dims, box, options.budget, "emission");
        if (!child.read(v.emission->values().data(),
                        v.emission->values().size() * sizeof(glm::vec3)))
            crashed(child.wait());
    }
    if (const std::string how = child.wait(); !how.empty()) crashed(how);
    validateDust(v.dust, path.string() + ": grid 'density'");
    if (hasEmission)
        validateEmission(
            *v.emission,
            path.string() + (r.emission == (k_emissionGrid | k_cdGrid) ? ": grids 'emission' * 'Cd'"
                             : r.emission == k_emissionGrid            ? ": grid 'emission'"
                                                                       : ": grid 'Cd'"));
    return v;
}

}  // namespace dustdome::volumes
