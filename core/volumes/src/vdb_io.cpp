// OpenVDB read and write: the only translation unit that includes OpenVDB (its headers compile
// slowly; volume_io.h keeps them out of every other file). Reading runs here in a contained
// child (readVdbInChild); readVdb, the parent's side, is in vdb_read.cpp (vdb_reader.h).
#include "dustdome/base/atomic_file.h"
#include "dustdome/base/check.h"
#include "dustdome/base/contained.h"
#include "dustdome/base/version.h"
#include "dustdome/volumes/vdb_header.h"
#include "dustdome/volumes/volume_io.h"
#include "vdb_reader.h"

#include <glm/common.hpp>

#include <openvdb/io/File.h>
#include <openvdb/math/Maps.h>
#include <openvdb/openvdb.h>
#include <openvdb/tools/Dense.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <mutex>
#include <sstream>
#include <vector>

namespace dustdome::volumes {
namespace {

void initOpenVdb() {
    static std::once_flag once;
    std::call_once(once, [] { openvdb::initialize(); });
}

[[noreturn]] void bad(const std::filesystem::path& file, const std::string& what) {
    badVdb(file, what);
}

// Metadata dustdome writes so that a volume reads back with exactly its dims and box, whatever
// voxels are zero (OpenVDB stores zero voxels as inactive background).
constexpr const char* k_metaDims = "dustdome_dims";
constexpr const char* k_metaOrigin = "dustdome_box_origin";
constexpr const char* k_metaSize = "dustdome_box_size";

struct Placement {
    openvdb::CoordBBox bbox;  // index range of the dense volume
    Box box;                  // its world box
};

// The world box of an index range under an axis-aligned transform (index -> world is
// w = scale * ijk + translation, voxel centres at integer ijk).
Placement placementOf(const std::filesystem::path& file, const openvdb::GridBase& grid,
                      const openvdb::CoordBBox& bbox, const std::array<std::int64_t, 3>& extent) {
    const openvdb::math::Transform& xf = grid.transform();
    const std::string name = grid.getName();
    if (!xf.isLinear())
        bad(file, "grid '" + name +
                      "' has a non-linear (frustum) transform; dustdome needs an "
                      "axis-aligned voxel grid (resample it in the authoring tool)");
    const openvdb::math::Mat4d m = xf.baseMap()->getAffineMap()->getMat4();
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c)
            if (r != c && std::abs(m(r, c)) > 1e-9 * std::abs(m(r, r)))
                bad(file, "grid '" + name +
                              "' has a rotated or sheared transform; dustdome "
                              "needs axis-aligned voxels (resample it)");
    glm::dvec3 scale, translate;
    for (int a = 0; a < 3; ++a) {
        scale[a] = m(a, a);
        translate[a] = m(3, a);  // OpenVDB matrices act on row vectors: translation in row 3
        if (!(scale[a] > 0.0))
            bad(file, "grid '" + name + "' has a mirrored or degenerate transform (voxel size " +
                          std::to_string(scale[a]) + " on axis " + "xyz"[a] + ")");
    }
    const openvdb::Coord lo = bbox.min();
    Placement p;
    p.bbox = bbox;
    for (int a = 0; a < 3; ++a) {
        p.box.origin[a] = translate[a] + scale[a] * (lo[a] - 0.5);
        p.box.size[a] = scale[a] * double(extent[std::size_t(a)]);
    }
    return p;
}

bool sameTransform(const openvdb::GridBase& a, const openvdb::GridBase& b) {
    return a.transform() == b.transform();
}

std::string typeOf(const openvdb::GridBase& g) {
    return g.valueType();
}

void sendError(int fd, const std::string& message) {
    VdbReply r;
    r.messageBytes = std::uint32_t(std::min<std::size_t>(message.size(), 1u << 16));
    writeAll(fd, &r, sizeof r);
    writeAll(fd, message.data(), r.messageBytes);
}

// The dense volume travels in chunks of consecutive voxels in x-fastest order, each a box of
// whole rows (or of part of one row), at most k_vdbChunkVoxels: the child's memory is its tree
// plus one chunk, whatever the volume's size.
std::vector<openvdb::CoordBBox> chunksOf(const openvdb::CoordBBox& bbox,
                                         const std::array<std::int64_t, 3>& n) {
    std::vector<openvdb::CoordBBox> out;
    const std::int64_t rowsPerChunk = std::max<std::int64_t>(1, k_vdbChunkVoxels / n[0]);
    const std::int64_t xPerChunk = std::min(n[0], k_vdbChunkVoxels);
    for (std::int64_t z = 0; z < n[2]; ++z)
        for (std::int64_t y = 0; y < n[1]; y += rowsPerChunk) {
            const std::int64_t y1 = std::min(n[1], y + rowsPerChunk) - 1;
            for (std::int64_t x = 0; x < n[0]; x += xPerChunk) {
                const std::int64_t x1 = std::min(n[0], x + xPerChunk) - 1;
                const openvdb::Coord lo = bbox.min();
                out.emplace_back(
                    openvdb::Coord(int(lo.x() + x), int(lo.y() + y), int(lo.z() + z)),
                    openvdb::Coord(int(lo.x() + x1), int(lo.y() + y1), int(lo.z() + z)));
            }
        }
    return out;
}

template <typename VdbGrid>
std::size_t copyChunk(const VdbGrid& grid, const openvdb::CoordBBox& chunk,
                      typename VdbGrid::ValueType* out) {
    openvdb::tools::Dense<typename VdbGrid::ValueType, openvdb::tools::LayoutXYZ> dense(chunk, out);
    openvdb::tools::copyToDense(grid, dense, /*serial=*/true);
    return std::size_t(chunk.volume());
}

}  // namespace

// The child's work: read the file with OpenVDB, check it, send the dense grids.
int readVdbInChild(const std::filesystem::path& path, const VolumeReadOptions& options,
                   std::uint64_t memoryLimit, int fd) {
    try {
        initOpenVdb();
        openvdb::GridPtrVecPtr grids;
        try {
            openvdb::io::File file(path.string());
            file.open(
                false);  // read everything now; no delayed loading from a file that may change
            grids = file.getGrids();
            file.close();
        } catch (const openvdb::Exception& e) {
            bad(path, std::string("not a readable OpenVDB file (") + e.what() + ")");
        }
        auto find = [&](const std::string& name) -> openvdb::GridBase::Ptr {
            for (const auto& g : *grids)
                if (g && g->getName() == name) return g;
            return nullptr;
        };
        const openvdb::GridBase::Ptr densityBase = find("density");
        if (!densityBase) {
            std::vector<std::string> sorted;
            for (const auto& g : *grids)
                if (g) sorted.push_back(g->getName());
            std::sort(sorted.begin(), sorted.end());
            std::ostringstream names;
            for (const auto& n : sorted) names << (names.tellp() > 0 ? ", " : "") << n;
            bad(path, "no grid named 'density' (the file has: " +
                          (sorted.empty() ? std::string("no grids") : names.str()) + ")");
        }
        const auto density = openvdb::gridPtrCast<openvdb::FloatGrid>(densityBase);
        if (!density)
            bad(path, "grid 'density' is of type " + typeOf(*densityBase) + ", expected float");
        const openvdb::GridBase::Ptr emissionBase = find("emission");
        const openvdb::GridBase::Ptr cdBase = find("Cd");
        const auto emissionGrey =
            emissionBase ? openvdb::gridPtrCast<openvdb::FloatGrid>(emissionBase) : nullptr;
        const auto emissionRgb =
            emissionBase ? openvdb::gridPtrCast<openvdb::Vec3SGrid>(emissionBase) : nullptr;
        const auto cd = cdBase ? openvdb::gridPtrCast<openvdb::Vec3SGrid>(cdBase) : nullptr;
        for (const openvdb::GridBase::Ptr& g : {emissionBase, cdBase})
            if (g && !sameTransform(*g, *density))
                bad(path, "grid '" + g->getName() +
                              "' has a different transform from grid 'density'; dustdome needs "
                              "them on the same voxels");
        if (emissionBase && !emissionGrey && !emissionRgb)
            bad(path, "grid 'emission' is of type " + typeOf(*emissionBase) +
                          ", expected float or vec3s");
        if (cdBase && !cd)
            bad(path, "grid 'Cd' is of type " + typeOf(*cdBase) + ", expected vec3s");

        // The dense index range: dustdome's own metadata, else the active voxels' bounding box.
        // Its edges in 64 bits: CoordBBox::dim() is int32 and overflowed for voxels far apart.
        openvdb::CoordBBox bbox;
        std::array<std::int64_t, 3> extent{};
        if (const auto meta = density->getMetadata<openvdb::Vec3IMetadata>(k_metaDims)) {
            const openvdb::Vec3i n = meta->value();
            for (int a = 0; a < 3; ++a) extent[std::size_t(a)] = n[a];
            checkedVdbDims(path, extent, false, options.budget, "(dustdome_dims metadata)");
            bbox =
                openvdb::CoordBBox(openvdb::Coord(0), openvdb::Coord(n[0] - 1, n[1] - 1, n[2] - 1));
        } else {
            bbox = density->evalActiveVoxelBoundingBox();
            if (bbox.empty()) bad(path, "grid 'density' has no active voxels");
            for (int a = 0; a < 3; ++a)
                extent[std::size_t(a)] =
                    std::int64_t(bbox.max()[a]) - std::int64_t(bbox.min()[a]) + 1;
        }
        const bool hasEmission = emissionBase || cdBase;
        const GridDims dims =
            checkedVdbDims(path, extent, hasEmission, options.budget, "(its active voxels)");
        Placement placement = placementOf(path, *density, bbox, extent);
        // dustdome's own box, bit-exact (the transform's translation is the first voxel's centre).
        const auto metaOrigin = density->getMetadata<openvdb::Vec3DMetadata>(k_metaOrigin);
        const auto metaSize = density->getMetadata<openvdb::Vec3DMetadata>(k_metaSize);
        if (metaOrigin && metaSize) {
            const openvdb::Vec3d mo = metaOrigin->value(), ms = metaSize->value();
            const Box stored{{mo[0], mo[1], mo[2]}, {ms[0], ms[1], ms[2]}};
            const glm::dvec3 tol = 1e-9 * glm::max(stored.size, glm::dvec3(1.0));
            const glm::dvec3 d0 = glm::abs(stored.origin - placement.box.origin);
            const glm::dvec3 d1 = glm::abs(stored.size - placement.box.size);
            if (d0.x <= tol.x && d0.y <= tol.y && d0.z <= tol.z && d1.x <= tol.x && d1.y <= tol.y &&
                d1.z <= tol.z)
                placement.box = stored;  // else the transform was edited since: trust it
        }
        if (options.box) placement.box = *options.box;
        placement.box.validate(path.string() + ": grid 'density'");

        VdbReply r;
        r.ok = 1;
        r.dims[0] = dims.nx;
        r.dims[1] = dims.ny;
        r.dims[2] = dims.nz;
        for (int a = 0; a < 3; ++a) {
            r.origin[a] = placement.box.origin[a];
            r.size[a] = placement.box.size[a];
        }
        r.emission = (emissionBase ? k_emissionGrid : 0) | (cdBase ? k_cdGrid : 0);
        // The file is decoded; copying its voxels takes time in proportion to their number:
        // 0.5 s and 1 s per 20 million voxels per grid (about 10x what it takes).
        const int gridsToCopy = 1 + (emissionBase ? 1 : 0) + (cdBase ? 1 : 0);
        setContainedCpuLimit(0.5 + double(dims.bytes(1)) * gridsToCopy / 20e6);
        if (!writeAll(fd, &r, sizeof r)) return 3;
        const std::vector<openvdb::CoordBBox> chunks = chunksOf(bbox, extent);
        std::vector<float> grey(
            std::size_t(std::min(dims.bytes(1), std::size_t(k_vdbChunkVoxels))));
        for (const openvdb::CoordBBox& c : chunks) {
            const std::size_t n = copyChunk(*density, c, grey.data());
            if (!writeAll(fd, grey.data(), n * sizeof(float))) return 3;
        }
        if (hasEmission) {
            // `emission` (float or vec3s) times `Cd` (vec3s) where both are present.
            static_assert(sizeof(openvdb::Vec3s) == sizeof(glm::vec3));
            std::vector<openvdb::Vec3s> rgb(grey.size()), colour(cd ? grey.size() : 0);
            for (const openvdb::CoordBBox& c : chunks) {
                const std::size_t n = std::size_t(c.volume());
                if (emissionGrey) {
                    copyChunk(*emissionGrey, c, grey.data());
                    for (std::size_t i = 0; i < n; ++i) rgb[i] = openvdb::Vec3s(grey[i]);
                } else if (emissionRgb) {
                    copyChunk(*emissionRgb, c, rgb.data());
                }
                if (cd) {
                    copyChunk(*cd, c, colour.data());
                    for (std::size_t i = 0; i < n; ++i)
                        rgb[i] = emissionBase ? rgb[i] * colour[i] : colour[i];
                }
                if (!writeAll(fd, rgb.data(), n * sizeof(openvdb::Vec3s))) return 3;
            }
        }
        return 0;
    } catch (const std::bad_alloc&) {
        sendError(fd, path.string() + ": OpenVDB's reader needed more than the " +
                          formatBytes(memoryLimit) +
                          " a file of its size can need (or the memory budget allows): the file "
                          "is corrupt, or raise the budget (--memory-budget)");
    } catch (const Error& e) {
        sendError(fd, e.what());
    } catch (const std::exception& e) {
        sendError(fd, path.string() + ": not a readable OpenVDB file (" + e.what() + ")");
    }
    return 0;
}

void writeVdbGrids(const std::filesystem::path& path, const std::vector<VdbGridRef>& refs,
                   bool dustdomeMetadata) {
    initOpenVdb();
    DD_CHECK(!refs.empty());
    const auto dimsOf = [](const VdbGridRef& r) {
        return r.scalar ? r.scalar->dims() : r.vector->dims();
    };
    const auto boxOf = [](const VdbGridRef& r) {
        return r.scalar ? r.scalar->box() : r.vector->box();
    };
    const GridDims n = dimsOf(refs.front());
    const Box box = boxOf(refs.front());
    const glm::dvec3 e = box.size / glm::dvec3(n.nx, n.ny, n.nz);
    const glm::dvec3 o = box.origin + 0.5 * e;  // index (0, 0, 0)'s centre
    openvdb::math::MapBase::Ptr map;
    if (e.x == e.y && e.y == e.z)
        map = std::make_shared<openvdb::math::UniformScaleTranslateMap>(
            e.x, openvdb::Vec3d(o.x, o.y, o.z));
    else
        map = std::make_shared<openvdb::math::ScaleTranslateMap>(openvdb::Vec3d(e.x, e.y, e.z),
                                                                 openvdb::Vec3d(o.x, o.y, o.z));
    const auto xf = std::make_shared<openvdb::math::Transform>(map);
    const openvdb::CoordBBox bbox(openvdb::Coord(0), openvdb::Coord(n.nx - 1, n.ny - 1, n.nz - 1));

    openvdb::GridPtrVec grids;
    for (const VdbGridRef& r : refs) {
        DD_CHECK((r.scalar != nullptr) != (r.vector != nullptr));
        DD_CHECK(dimsOf(r) == n && boxOf(r) == box);
        openvdb::GridBase::Ptr grid;
        if (r.scalar) {
            auto g = openvdb::FloatGrid::create(0.0f);
            // copyFromDense only reads the dense array; Dense's interface is non-const.
            openvdb::tools::Dense<float, openvdb::tools::LayoutXYZ> dense(
                bbox, const_cast<float*>(r.scalar->values().data()));
            openvdb::tools::copyFromDense(dense, *g, 0.0f);
            // copyFromDense drops NaN as "equal to the background": keep the file faithful.
            auto acc = g->getAccessor();
            for (int k = 0; k < n.nz; ++k)
                for (int j = 0; j < n.ny; ++j)
                    for (int i = 0; i < n.nx; ++i)
                        if (!std::isfinite(r.scalar->at(i, j, k)))
                            acc.setValueOn(openvdb::Coord(i, j, k), r.scalar->at(i, j, k));
            grid = g;
        } else {
            auto g = openvdb::Vec3SGrid::create(openvdb::Vec3s(0.0f));
            static_assert(sizeof(openvdb::Vec3s) == sizeof(glm::vec3));
            openvdb::tools::Dense<openvdb::Vec3s, openvdb::tools::LayoutXYZ> dense(
                bbox, reinterpret_cast<openvdb::Vec3s*>(
                          const_cast<glm::vec3*>(r.vector->values().data())));
            openvdb::tools::copyFromDense(dense, *g, openvdb::Vec3s(0.0f));
            auto acc = g->getAccessor();
            for (int k = 0; k < n.nz; ++k)
                for (int j = 0; j < n.ny; ++j)
                    for (int i = 0; i < n.nx; ++i) {
                        const glm::vec3 v = r.vector->at(i, j, k);
                        if (!std::isfinite(v.x) || !std::isfinite(v.y) || !std::isfinite(v.z))
                            acc.setValueOn(openvdb::Coord(i, j, k), openvdb::Vec3s(v.x, v.y, v.z));
                    }
            grid = g;
        }
        grid->setName(r.name);
        grid->setTransform(xf);
        grid->setGridClass(openvdb::GRID_FOG_VOLUME);
        if (dustdomeMetadata) {
            grid->insertMeta(k_metaDims, openvdb::Vec3IMetadata(openvdb::Vec3i(n.nx, n.ny, n.nz)));
            grid->insertMeta(k_metaOrigin, openvdb::Vec3DMetadata(openvdb::Vec3d(
                                               box.origin.x, box.origin.y, box.origin.z)));
            grid->insertMeta(k_metaSize, openvdb::Vec3DMetadata(
                                             openvdb::Vec3d(box.size.x, box.size.y, box.size.z)));
        }
        grids.push_back(grid);
    }
    openvdb::MetaMap meta;
    if (dustdomeMetadata)
        meta.insertMeta("creator",
                        openvdb::StringMetadata("dustdome " + std::string(versionString())));
    AtomicFile out(path);
    try {
        openvdb::io::File file(out.tempPath().string());
        file.write(grids, meta);
        file.close();
    } catch (const openvdb::Exception& ex) {
        bad(path, std::string("cannot write OpenVDB file (") + ex.what() + ")");
    }
    out.commit();
}

void writeVdb(const std::filesystem::path& path, const Volume& volume) {
    std::vector<VdbGridRef> refs{{"density", &volume.dust, nullptr}};
    if (volume.emission) refs.push_back({"emission", nullptr, &*volume.emission});
    writeVdbGrids(path, refs, true);
}

}  // namespace dustdome::volumes
