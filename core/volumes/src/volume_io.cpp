#include "dustdome/volumes/volume_io.h"

#include <cctype>
#include <cmath>
#include <sstream>

namespace dustdome::volumes {
namespace {

std::string lowerExtension(const std::filesystem::path& p) {
    std::string e = p.extension().string();
    for (char& c : e) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return e;
}

// Counts bad components (NaN/Inf, then negative) over a grid; reports the first of each kind.
template <typename T, typename Component>
void validateValues(const Grid<T>& grid, const std::string& where, Component component,
                    int components) {
    const GridDims n = grid.dims();
    std::size_t nonFinite = 0, negative = 0, firstNonFinite = 0, firstNegative = 0;
    float firstNegativeValue = 0.0f;
    const auto& v = grid.values();
    for (std::size_t i = 0; i < v.size(); ++i) {
        bool nf = false, neg = false;
        float negValue = 0.0f;
        for (int c = 0; c < components; ++c) {
            const float x = component(v[i], c);
            if (!std::isfinite(x))
                nf = true;
            else if (x < 0.0f && !neg) {
                neg = true;
                negValue = x;
            }
        }
        if (nf && nonFinite++ == 0) firstNonFinite = i;
        if (neg && negative++ == 0) {
            firstNegative = i;
            firstNegativeValue = negValue;
        }
    }
    auto voxel = [&](std::size_t i) {
        const std::size_t nx = static_cast<std::size_t>(n.nx), ny = static_cast<std::size_t>(n.ny);
        std::ostringstream s;
        s << "(" << i % nx << ", " << (i / nx) % ny << ", " << i / (nx * ny) << ")";
        return s.str();
    };
    std::ostringstream s;
    if (nonFinite > 0)
        s << where << ": " << nonFinite << (nonFinite == 1 ? " voxel is" : " voxels are")
          << " NaN or infinite, the first at voxel " << voxel(firstNonFinite);
    if (negative > 0)
        s << (nonFinite > 0 ? "; " : "") << where << ": " << negative
          << (negative == 1 ? " voxel is" : " voxels are") << " negative, the first "
          << firstNegativeValue << " at voxel " << voxel(firstNegative);
    if (nonFinite > 0 || negative > 0) throw Error(s.str());
}

}  // namespace

void validateDust(const DustGrid& grid, const std::string& where) {
    validateValues(
        grid, where, [](float x, int) { return x; }, 1);
}

void validateEmission(const EmissionGrid& grid, const std::string& where) {
    validateValues(
        grid, where, [](const glm::vec3& x, int c) { return x[c]; }, 3);
}

Volume readVolume(const std::filesystem::path& path, const VolumeReadOptions& options) {
    const std::string ext = lowerExtension(path);
    if (ext == ".vdb") return readVdb(path, options);
    if (ext == ".json" || ext == ".raw") return readRawVolume(path, options);
    throw Error(path.string() +
                ": unknown volume format (expected .vdb, or .json/.raw for raw float32 with a "
                "JSON sidecar)");
}

std::optional<VolumeShape> probeVolume(const std::filesystem::path& path) {
    const std::string ext = lowerExtension(path);
    if (ext == ".vdb") return probeVdb(path);
    if (ext == ".json" || ext == ".raw") return probeRawVolume(path);
    throw Error(path.string() +
                ": unknown volume format (expected .vdb, or .json/.raw for raw float32 with a "
                "JSON sidecar)");
}

void writeVolume(const std::filesystem::path& path, const Volume& volume) {
    const std::string ext = lowerExtension(path);
    if (ext == ".vdb") return writeVdb(path, volume);
    if (ext == ".json" || ext == ".raw") return writeRawVolume(path, volume);
    throw Error(path.string() +
                ": unknown volume format (expected .vdb, or .json/.raw for raw float32 with a "
                "JSON sidecar)");
}

}  // namespace dustdome::volumes
