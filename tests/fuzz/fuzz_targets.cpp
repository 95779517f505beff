#include "fuzz_targets.h"

#include "dustdome/base/atomic_file.h"
#include "dustdome/base/error.h"
#include "dustdome/optics/table_cache.h"
#include "dustdome/reconstruct/inputs.h"
#include "dustdome/scene/scene_json.h"
#include "dustdome/timeline/show.h"
#include "dustdome/volumes/generator.h"
#include "dustdome/volumes/vdb_header.h"
#include "dustdome/volumes/volume_io.h"

#include <unistd.h>

#include <cstring>
#include <fstream>
#include <string_view>

namespace dustdome::fuzz {
namespace fs = std::filesystem;

const fs::path& scratchFolder() {
    static const fs::path dir = [] {
        const fs::path d =
            fs::temp_directory_path() / ("dustdome-fuzz-" + std::to_string(::getpid()));
        fs::create_directories(d);
        return d;
    }();
    return dir;
}

namespace {

std::string_view text(const std::uint8_t* data, std::size_t size) {
    return {reinterpret_cast<const char*>(data), size};
}

// The input as a file, without AtomicFile's fsync (thousands of inputs a second; nothing else
// reads these files).
void writeInput(const fs::path& file, std::string_view bytes) {
    std::ofstream out(file, std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), std::streamsize(bytes.size()));
}

// Runs `f`; 1 when it refused the input with a dustdome::Error (an accepted outcome), 0 when it
// accepted it. Any other exception escapes to the driver, which reports it as a bug.
template <class F>
int outcome(F&& f) {
    try {
        f();
        return 0;
    } catch (const Error&) {
        return 1;
    }
}

// Writes the input to `file` and runs `read` on it, as outcome() does.
template <class F>
int readAsFile(const fs::path& file, const std::uint8_t* data, std::size_t size, F&& read) {
    writeInput(file, text(data, size));
    return outcome([&] { read(file); });
}

// A volume small enough to read thousands of times a second: 6x5x4 voxels with emission.
volumes::Volume smallVolume() {
    scene::DustGeneratorRecipe r;
    r.resolution = 6;
    volumes::Volume v;
    v.dust = volumes::generateNebula(r, {{-1, -1, -1}, {2, 1.6, 1.4}}, 1.0,
                                     volumes::MemoryBudget(std::uint64_t{1} << 30));
    v.emission = volumes::EmissionGrid(v.dust.dims(), v.dust.box(),
                                       volumes::MemoryBudget(std::uint64_t{1} << 30));
    for (std::size_t i = 0; i < v.emission->values().size(); ++i)
        v.emission->values()[i] = glm::vec3(float(i % 5), 0.5f, 0.25f);
    return v;
}

// The budget the readers get: large enough for every valid seed, small enough that an input
// claiming gigabytes is refused rather than allocated.
const volumes::MemoryBudget k_budget(std::uint64_t{64} << 20);

// ---- show files ----
const fs::path& showFolder() {
    static const fs::path dir = [] {
        const fs::path d = scratchFolder() / "show";
        fs::create_directories(d);
        // Files a show may name, so that the parser gets past its checks of them.
        volumes::writeVolume(d / "nebula.vdb", smallVolume());
        volumes::writeVolume(d / "nebula.json", smallVolume());
        writeFileAtomically(d / "sky.exr", "");
        return d;
    }();
    return dir;
}

int runShow(const std::uint8_t* data, std::size_t size) {
    return outcome([&] {
        const timeline::Show show =
            timeline::Show::parse(text(data, size), "fuzz.yaml", showFolder());
        // Evaluate what the parser accepted, at its ends, inside and outside: curves at extreme
        // values are where undefined behaviour would hide (float-to-int casts, overflow).
        scene::SceneState s;
        const std::int64_t a = show.firstFrame(), b = show.lastFrame();
        for (const std::int64_t f : {a, b, a + (b - a) / 2, a - 1, b + 1}) show.evaluateFrame(f, s);
        for (const double t : {-1e300, 0.0, 0.5, 1e300}) show.evaluateTime(t, s);
        (void)scene::toJson(s);
    });
}

std::vector<std::string> showSeeds() {
    return {R"(version: 1
show: {name: seed, fps: 24, frame_start: 2, duration: 3}
dome: {size: 512, fov: 200, tilt: {keys: [{t: 0, value: 10}, {frame: 30, value: 20, interp: step}]}}
camera:
  position: {keys: [{t: 0, value: [0, 0, 10]}, {t: 1, value: [1, 2, 3]}, {t: 2, value: [-1, 0, 4]}],
             constant_speed: true, progress: {keys: [{t: 0, value: 0}, {t: 2, value: 1}]}}
  look_at: [0, 0, 0]
  up: [0, 1, 0]
  exposure: -1
nebula:
  interstellar_extinction: 0.1
  dust:
    file: nebula.vdb
    box: {origin: [-2, -2, -2], size: [4, 4, 4]}
    density_scale: {keys: [{t: 0, value: 1}, {t: 1, value: 2, interp: ease_in_out}]}
  optics: {albedo: 0.6, g: {keys: [{t: 0, value: 0.2}, {t: 2, value: 0.8}]}, rv: 3.1}
  emission: {file: nebula.json, strength: 2, color: [1, 0.5, 0.25]}
stars:
  - {name: a, position: &p [0.1, 0.2, 0.3], temperature: {keys: [{t: 0, value: B5V}, {t: 1, value: 9000}]}}
  - {name: b, position: *p, spectral_type: O7V, luminosity: 1000}
  - {name: c, color: [1, 0.8, 0.6]}
background: {file: sky.exr, exposure: 1, rotation: 90}
quality: {preset: final}
output: {directory: out, pattern: "{show}/{frame:06d}.{ext}", formats: [exr, png], png_bits: 16}
)",
            R"(show: {name: q, duration: 1}
camera:
  orientation: {keys: [{t: 0, value: {w: 1, x: 0, y: 0, z: 0}}, {t: 1, value: [0, 0, 1, 0]}]}
nebula: {dust: {generator: {resolution: 16, seed: 3, center: [0.1, 0, 0]}}}
)"};
}

const std::vector<std::string> k_yamlWords = {"[",
                                              "]",
                                              "{",
                                              "}",
                                              ":",
                                              ": ",
                                              ", ",
                                              "- ",
                                              "\n",
                                              "\n  ",
                                              "  ",
                                              "&a ",
                                              "*a",
                                              "<<: *a",
                                              "!!str ",
                                              "!!binary ",
                                              "|\n  ",
                                              ">-\n  ",
                                              "'",
                                              "\"",
                                              "\\u0000",
                                              "#",
                                              "~",
                                              "null",
                                              "---\n",
                                              "...\n",
                                              "keys: ",
                                              "value: ",
                                              "t: ",
                                              "frame: ",
                                              "interp: ",
                                              "constant_speed: true",
                                              "progress: ",
                                              "1e308",
                                              "-1.7e308",
                                              "5e-324",
                                              "1e999",
                                              "nan",
                                              ".inf",
                                              "-0",
                                              "0x10",
                                              "4294967297",
                                              "9223372036854775808",
                                              "2147483648",
                                              "-2147483649",
                                              "{show}",
                                              "{frame}",
                                              "{frame:018d}",
                                              "{ext}",
                                              "..",
                                              "/",
                                              "\\",
                                              "\t",
                                              "name: ",
                                              "show: ",
                                              "stars: ",
                                              "camera: ",
                                              "position: ",
                                              "look_at: ",
                                              "orientation: ",
                                              "{w: 1e308, x: 0, y: 0, z: 0}",
                                              "output: ",
                                              "pattern: ",
                                              "directory: ",
                                              "background: ",
                                              "file: ",
                                              "nebula: ",
                                              "dust: ",
                                              "generator: ",
                                              "resolution: 2048",
                                              "emission: ",
                                              "duration: ",
                                              "fps: ",
                                              "frame_end: ",
                                              "dome: ",
                                              "size: ",
                                              "B5V",
                                              "[1e9, -1e9, 1e9]",
                                              "\xff\xfe",
                                              "\xc3\x28"};

// ---- raw volumes: the sidecar ----
const fs::path& rawFolder() {
    static const fs::path dir = [] {
        const fs::path d = scratchFolder() / "raw";
        fs::create_directories(d);
        volumes::writeVolume(d / "v.json", smallVolume());  // v.raw, v.emission.raw
        return d;
    }();
    return dir;
}

int runSidecar(const std::uint8_t* data, std::size_t size) {
    return readAsFile(rawFolder() / "v.json", data, size, [](const fs::path& sidecar) {
        (void)volumes::readVolume(sidecar, {.budget = k_budget});
        (void)volumes::probeVolume(sidecar);
    });
}

std::vector<std::string> sidecarSeeds() {
    rawFolder();
    return {readFile(rawFolder() / "v.json")};
}

const std::vector<std::string> k_jsonWords = {"{",
                                              "}",
                                              "[",
                                              "]",
                                              ",",
                                              ":",
                                              "\"",
                                              "\"dims\"",
                                              "\"version\"",
                                              "\"grids\"",
                                              "\"box\"",
                                              "\"origin\"",
                                              "\"size\"",
                                              "\"file\"",
                                              "\"components\"",
                                              "\"layout\"",
                                              "\"format\"",
                                              "\"density\"",
                                              "\"emission\"",
                                              "\"v.raw\"",
                                              "\"v.emission.raw\"",
                                              "\"../v.raw\"",
                                              "\"/dev/zero\"",
                                              "1e308",
                                              "-1",
                                              "0",
                                              "1.5",
                                              "4294967297",
                                              "18446744073709551615",
                                              "1048577",
                                              "2147483648",
                                              "null",
                                              "true",
                                              "\"\\u0000\"",
                                              "[6, 5, 4]",
                                              "[1000, 1000, 1000]"};

// ---- OpenVDB ----
std::vector<std::string> vdbSeeds() {
    const fs::path d = scratchFolder() / "vdb-seeds";
    fs::create_directories(d);
    const volumes::Volume v = smallVolume();
    volumes::writeVdb(d / "dustdome.vdb", v);
    // As a third-party tool writes it: inactive zeros, no dustdome metadata, float emission.
    volumes::Grid<float> grey(v.dust.dims(), v.dust.box(), k_budget);
    for (std::size_t i = 0; i < grey.values().size(); ++i) grey.values()[i] = float(i % 3);
    volumes::writeVdbGrids(
        d / "third_party.vdb",
        {{"density", &v.dust}, {"emission", &grey}, {"Cd", nullptr, &*v.emission}}, false);
    return {readFile(d / "dustdome.vdb"), readFile(d / "third_party.vdb")};
}

int runVdbHeader(const std::uint8_t* data, std::size_t size) {
    return outcome([&] { (void)volumes::parseVdbHeader(text(data, size), "fuzz.vdb"); });
}

int runVdb(const std::uint8_t* data, std::size_t size) {
    return readAsFile(scratchFolder() / "fuzz.vdb", data, size, [](const fs::path& file) {
        (void)volumes::readVolume(file, {.budget = k_budget});
    });
}

// ---- FITS ----
std::string fitsCard(const std::string& key, const std::string& value) {
    std::string c = key;
    c.resize(8, ' ');
    c += "= " + std::string(value.size() < 20 ? 20 - value.size() : 0, ' ') + value;
    c.resize(80, ' ');
    return c;
}

std::vector<std::string> fitsSeeds() {
    // FITS standard 4.0 section 4.1: 80-character cards in 2880-byte blocks, big-endian data.
    std::string h = fitsCard("SIMPLE", "T") + fitsCard("BITPIX", "-32") + fitsCard("NAXIS", "2") +
                    fitsCard("NAXIS1", "8") + fitsCard("NAXIS2", "6") + fitsCard("CRPIX1", "4.5") +
                    fitsCard("CRPIX2", "3.5") + fitsCard("CRVAL1", "83.8") +
                    fitsCard("CRVAL2", "-5.4") + fitsCard("CDELT1", "-1.1E-05") +
                    fitsCard("CDELT2", "1.1E-05") + fitsCard("BSCALE", "1.0") +
                    fitsCard("BZERO", "0.0");
    std::string end = "END";
    end.resize(80, ' ');
    h += end;
    h.resize(2880, ' ');
    std::string pixels(2880, '\0');
    for (int i = 0; i < 48; ++i) {
        const float v = 0.5f + float(i % 7);
        std::uint32_t u;
        std::memcpy(&u, &v, 4);
        for (int b = 0; b < 4; ++b)
            pixels[std::size_t(4 * i + b)] = char((u >> (24 - 8 * b)) & 0xff);
    }
    std::string bytes8 = h;
    bytes8.replace(bytes8.find("BITPIX  =                  -32"), 30,
                   "BITPIX  =                    8");
    return {h + pixels, bytes8 + std::string(2880, '\x05')};
}

int runFits(const std::uint8_t* data, std::size_t size) {
    return readAsFile(scratchFolder() / "fuzz.fits", data, size,
                      [](const fs::path& file) { (void)reconstruct::readSkyImage(file); });
}

const std::vector<std::string> k_fitsWords = {"NAXIS   =                    3",
                                              "NAXIS1  =               100000",
                                              "BITPIX  =                  -64",
                                              "BITPIX  =                   16",
                                              "BLANK   =                   -1",
                                              "BZERO   =                32768",
                                              "XTENSION= 'IMAGE   '",
                                              "END",
                                              "        ",
                                              "CD1_1   =                  0.0",
                                              "CROTA2  =                 1E99",
                                              "'unterminated"};

// ---- table cache entries ----
const optics::ScatteringTableParams& tableParams() {
    static const optics::ScatteringTableParams p = [] {
        optics::ScatteringTableParams q;
        q.grid = {5, 0.0, 4.0, 8};
        q.photons = 200;
        return q;
    }();
    return p;
}

std::vector<std::string> tableSeeds() {
    return {optics::encodeTableEntry(tableParams().cacheKey(),
                                     optics::computeScatteringTable(tableParams()))};
}

int runTable(const std::uint8_t* data, std::size_t size) {
    std::string why;
    return optics::decodeTableEntry(text(data, size), tableParams().cacheKey(), &why) ? 0 : 1;
}

}  // namespace

const std::vector<Target>& targets() {
    static const std::vector<Target> t = {
        {"show", "show files (timeline::Show::parse, then evaluation)", runShow, showSeeds,
         &k_yamlWords},
        {"sidecar", "raw volume sidecars (volumes::readVolume on .json)", runSidecar, sidecarSeeds,
         &k_jsonWords},
        {"vdb-header", "the structure of VDB files (volumes::parseVdbHeader)", runVdbHeader,
         vdbSeeds, nullptr},
        {"vdb", "VDB files end to end (volumes::readVolume: the header, then OpenVDB contained)",
         runVdb, vdbSeeds, nullptr},
        {"fits", "FITS images (reconstruct::readSkyImage)", runFits, fitsSeeds, &k_fitsWords},
        {"table", "scattering-table cache entries (optics::decodeTableEntry)", runTable, tableSeeds,
         nullptr},
    };
    return t;
}

}  // namespace dustdome::fuzz
