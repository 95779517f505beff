// Raw float32 volumes with a JSON sidecar (docs/volumes.md "Raw float32 with a JSON sidecar").
#include "dustdome/base/atomic_file.h"
#include "dustdome/base/check.h"
#include "dustdome/base/suggest.h"
#include "dustdome/volumes/volume_io.h"
#include "named_grid.h"

#include <nlohmann/json.hpp>

#include <bit>
#include <cstring>
#include <fstream>
#include <optional>
#include <vector>

namespace dustdome::volumes {
namespace {

using nlohmann::json;
using nlohmann::ordered_json;  // writing: keys in the order docs/volumes.md shows them

static_assert(std::endian::native == std::endian::little,
              "raw volumes are little-endian float32; add byte swapping for this platform");

constexpr const char* k_format = "dustdome-raw-volume";
constexpr int k_version = 1;

struct Paths {
    std::filesystem::path sidecar, density, emission;
};

Paths pathsFor(const std::filesystem::path& p) {
    std::filesystem::path stem = p;
    stem.replace_extension();
    return {std::filesystem::path(stem).concat(".json"), std::filesystem::path(stem).concat(".raw"),
            std::filesystem::path(stem).concat(".emission.raw")};
}

// "line:col" of a byte offset, for JSON syntax errors.
SourceLocation locate(const std::string& file, const std::string& text, std::size_t byte) {
    SourceLocation loc{file, 1, 1};
    for (std::size_t i = 0; i < byte && i < text.size(); ++i) {
        if (text[i] == '\n') {
            ++loc.line;
            loc.column = 1;
        } else {
            ++loc.column;
        }
    }
    return loc;
}

[[noreturn]] void bad(const std::string& file, const std::string& what) {
    throw Error(file + ": " + what);
}

void checkKeys(const json& object, const std::vector<std::string>& allowed, const std::string& file,
               const std::string& where) {
    for (const auto& [key, value] : object.items()) {
        bool known = false;
        for (const auto& a : allowed) known = known || a == key;
        if (!known) bad(file, "unknown key '" + where + key + "'" + didYouMean(key, allowed));
    }
}

const json& require(const json& object, const std::string& key, const std::string& file,
                    const std::string& where) {
    auto it = object.find(key);
    if (it == object.end()) bad(file, "missing key '" + where + key + "'");
    return *it;
}

glm::dvec3 readVec3(const json& j, const std::string& file, const std::string& name) {
    if (!j.is_array() || j.size() != 3) bad(file, "'" + name + "' must be an array of 3 numbers");
    glm::dvec3 v;
    for (int a = 0; a < 3; ++a) {
        if (!j[static_cast<std::size_t>(a)].is_number())
            bad(file, "'" + name + "' must be an array of 3 numbers");
        v[a] = j[static_cast<std::size_t>(a)].get<double>();
    }
    return v;
}

// True when `j` is an integer equal to `value`: nlohmann's get<int>() would wrap 4294967297 to 1.
bool isInteger(const json& j, long long value) {
    return (j.is_number_integer() && !j.is_number_unsigned() && j.get<long long>() == value) ||
           (j.is_number_unsigned() && value >= 0 &&
            j.get<std::uint64_t>() == static_cast<std::uint64_t>(value));
}

// A grid's data file, opened and its size checked against the sidecar's dims before anything is
// allocated for it (issue 18: a 1000^3 sidecar beside a 32-byte file allocated 4 GB first).
// Regular files only: a FIFO or a device is refused, never waited on or read forever.
std::ifstream openFloats(const std::filesystem::path& path, const std::string& gridName,
                         const GridDims& dims, int components) {
    std::error_code ec;
    const std::filesystem::file_status st = std::filesystem::status(path, ec);
    if (!std::filesystem::exists(st))
        bad(path.string(), "no such file (grid '" + gridName + "' of the sidecar)");
    if (!std::filesystem::is_regular_file(st))
        bad(path.string(), "not a regular file (grid '" + gridName + "' of the sidecar)");
    const std::uintmax_t size = std::filesystem::file_size(path, ec);
    const std::uint64_t expected = dims.bytes(sizeof(float) * std::size_t(components));
    if (ec || size != expected)
        bad(path.string(),
            std::to_string(ec ? 0 : size) + " bytes, but grid '" + gridName + "' of " + dims.str() +
                " x " + std::to_string(components) + " float32 needs " +
                (expected == SIZE_MAX ? std::string("more than 2^64") : std::to_string(expected)));
    std::ifstream in(path, std::ios::binary);
    if (!in) bad(path.string(), "cannot be opened (grid '" + gridName + "' of the sidecar)");
    return in;
}

void readFloats(std::ifstream& in, const std::filesystem::path& path, float* out,
                std::size_t count) {
    if (!in.read(reinterpret_cast<char*>(out), static_cast<std::streamsize>(count * sizeof(float))))
        bad(path.string(), "read failed");
}

void writeFloats(const std::filesystem::path& path, const void* data, std::size_t bytes) {
    writeFileAtomically(path, std::string_view(static_cast<const char*>(data), bytes));
}

}  // namespace

namespace {

// What a sidecar says, checked (docs/volumes.md "Raw float32 with a JSON sidecar").
struct Sidecar {
    std::string file;  // the sidecar, for messages
    GridDims dims;
    Box box;
    std::filesystem::path density;
    std::optional<std::filesystem::path> emission;
};

Sidecar readSidecar(const std::filesystem::path& path) {
    const Paths paths = pathsFor(path);
    Sidecar out;
    out.file = paths.sidecar.string();
    const std::string& file = out.file;
    std::error_code ec;
    if (!std::filesystem::exists(paths.sidecar, ec)) bad(file, "no such file (the JSON sidecar)");
    // A sidecar is a few hundred bytes; 1 MiB leaves room for any formatting.
    const std::string text = readFile(paths.sidecar, std::uint64_t{1} << 20);
    json doc;
    try {
        doc = json::parse(text);
    } catch (const json::parse_error& e) {
        throw InputError(locate(file, text, e.byte == 0 ? 0 : e.byte - 1),
                         std::string("invalid JSON: ") + e.what());
    } catch (const json::exception& e) {  // a number out of range (-1e999), ...
        bad(file, std::string("invalid JSON: ") + e.what());
    }
    if (!doc.is_object()) bad(file, "the sidecar must be a JSON object");
    checkKeys(doc, {"format", "version", "dims", "box", "layout", "grids"}, file, "");
    const json& format = require(doc, "format", file, "");
    if (!format.is_string() || format.get<std::string>() != k_format)
        bad(file, std::string("'format' must be \"") + k_format + "\"");
    const json& version = require(doc, "version", file, "");
    if (!isInteger(version, k_version))
        bad(file, "'version' must be " + std::to_string(k_version) + " (this dustdome reads " +
                      std::to_string(k_version) + ")");
    const json& dimsJ = require(doc, "dims", file, "");
    if (!dimsJ.is_array() || dimsJ.size() != 3)
        bad(file, "'dims' must be an array of 3 positive integers");
    int d[3];
    for (int a = 0; a < 3; ++a) {
        const json& x = dimsJ[static_cast<std::size_t>(a)];
        if (!x.is_number_integer() || x.get<long long>() <= 0 || x.get<long long>() > (1 << 20))
            bad(file, "'dims' must be an array of 3 positive integers");
        d[a] = x.get<int>();
    }
    out.dims = GridDims{d[0], d[1], d[2]};
    const json& boxJ = require(doc, "box", file, "");
    if (!boxJ.is_object()) bad(file, "'box' must be an object with 'origin' and 'size'");
    checkKeys(boxJ, {"origin", "size"}, file, "box.");
    out.box = Box{readVec3(require(boxJ, "origin", file, "box."), file, "box.origin"),
                  readVec3(require(boxJ, "size", file, "box."), file, "box.size")};
    out.box.validate(file);
    if (auto it = doc.find("layout"); it != doc.end())
        if (!it->is_string() || it->get<std::string>() != "float32-le-x-fastest")
            bad(file, "'layout' must be \"float32-le-x-fastest\"");
    const json& grids = require(doc, "grids", file, "");
    if (!grids.is_object()) bad(file, "'grids' must be an object");
    checkKeys(grids, {"density", "emission"}, file, "grids.");
    if (grids.find("density") == grids.end()) bad(file, "missing grid 'density' in 'grids'");

    auto gridFile = [&](const std::string& name, int components) {
        const json& g = grids.at(name);
        if (!g.is_object()) bad(file, "'grids." + name + "' must be an object");
        checkKeys(g, {"file", "components"}, file, "grids." + name + ".");
        const json& f = require(g, "file", file, "grids." + name + ".");
        if (!f.is_string() || f.get<std::string>().empty())
            bad(file, "'grids." + name + ".file' must be a file name");
        const json& c = require(g, "components", file, "grids." + name + ".");
        if (!isInteger(c, components))
            bad(file, "'grids." + name + ".components' must be " + std::to_string(components));
        return paths.sidecar.parent_path() / f.get<std::string>();
    };
    out.density = gridFile("density", 1);
    if (grids.find("emission") != grids.end()) out.emission = gridFile("emission", 3);
    return out;
}

}  // namespace

VolumeShape probeRawVolume(const std::filesystem::path& path) {
    const Sidecar s = readSidecar(path);
    return {s.dims, s.emission.has_value()};
}

Volume readRawVolume(const std::filesystem::path& path, const VolumeReadOptions& options) {
    const Sidecar s = readSidecar(path);
    const GridDims& dims = s.dims;
    const Box box = options.box.value_or(s.box);
    // Every data file's size and the budget for all grids are checked before any is allocated.
    std::ifstream densityIn = openFloats(s.density, "density", dims, 1);
    std::ifstream emissionIn;
    if (s.emission) emissionIn = openFloats(*s.emission, "emission", dims, 3);
    const std::uint64_t densityBytes = dims.bytes(sizeof(float));
    const std::uint64_t emissionBytes = s.emission ? dims.bytes(sizeof(glm::vec3)) : 0;
    options.budget.check(
        densityBytes > UINT64_MAX - emissionBytes ? UINT64_MAX : densityBytes + emissionBytes,
        s.file + ": volume (" + dims.str() + (s.emission ? " density and emission" : " density") +
            ")");

    Volume v;
    v.dust = gridForFile<DustGrid>(s.file, dims, box, options.budget, "density");
    readFloats(densityIn, s.density, v.dust.values().data(), dims.voxelCount());
    validateDust(v.dust, s.density.string() + ": grid 'density'");
    if (s.emission) {
        v.emission = gridForFile<EmissionGrid>(s.file, dims, box, options.budget, "emission");
        static_assert(sizeof(glm::vec3) == 3 * sizeof(float));
        readFloats(emissionIn, *s.emission, &v.emission->values().data()->x, 3 * dims.voxelCount());
        validateEmission(*v.emission, s.emission->string() + ": grid 'emission'");
    }
    return v;
}

void writeRawVolume(const std::filesystem::path& path, const Volume& volume) {
    const Paths paths = pathsFor(path);
    const DustGrid& g = volume.dust;
    const Box& b = g.box();
    ordered_json grids;
    grids["density"] = {{"file", paths.density.filename().string()}, {"components", 1}};
    if (volume.emission)
        grids["emission"] = {{"file", paths.emission.filename().string()}, {"components", 3}};
    ordered_json doc;
    doc["format"] = k_format;
    doc["version"] = k_version;
    doc["dims"] = {g.dims().nx, g.dims().ny, g.dims().nz};
    doc["box"] = {{"origin", {b.origin.x, b.origin.y, b.origin.z}},
                  {"size", {b.size.x, b.size.y, b.size.z}}};
    doc["layout"] = "float32-le-x-fastest";
    doc["grids"] = grids;
    writeFloats(paths.density, g.values().data(), g.bytes());
    if (volume.emission) {
        DD_CHECK(volume.emission->dims() == g.dims());
        writeFloats(paths.emission, volume.emission->values().data(), volume.emission->bytes());
    }
    // The sidecar last: a reader never finds a sidecar whose data files are not complete.
    writeFileAtomically(paths.sidecar, doc.dump(2) + "\n");
}

}  // namespace dustdome::volumes
