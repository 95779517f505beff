// Volume files (issue 5 item 4): OpenVDB and raw float32 + JSON sidecar, round trips, the grids
// third-party tools write, and the errors for bad input; and the done-when check: a generated
// nebula written as .vdb reads back and is listed by vdb_print with the right grid name, size
// and value range.
#include "dustdome/volumes/volume_io.h"
#include "dustdome/base/atomic_file.h"
#include "dustdome/volumes/generator.h"

#include "dustdome/testing/error_of.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <regex>
#include <string>

namespace dustdome::volumes {
namespace {

namespace fs = std::filesystem;

const MemoryBudget k_budget(std::uint64_t{4} << 30);

using dustdome::testing::errorOf;

class VolumeFiles : public ::testing::Test {
protected:
    void SetUp() override {
        m_dir = fs::path(DUSTDOME_BINARY_DIR) / "volumes_test_files" /
                ::testing::UnitTest::GetInstance()->current_test_info()->name();
        fs::remove_all(m_dir);
        fs::create_directories(m_dir);
    }
    fs::path path(const std::string& name) const { return m_dir / name; }
    fs::path m_dir;
};

Volume testVolume(bool withEmission) {
    Volume v;
    v.dust = DustGrid({6, 4, 3}, Box{{-1.5, 0.25, 2.0}, {3.0, 1.0, 1.5}}, k_budget);  // non-cubic
    for (std::size_t i = 0; i < v.dust.values().size(); ++i)
        v.dust.values()[i] = 0.125f * static_cast<float>(i % 7);  // includes zeros
    if (withEmission) {
        v.emission = EmissionGrid(v.dust.dims(), v.dust.box(), k_budget);
        for (std::size_t i = 0; i < v.emission->values().size(); ++i)
            v.emission->values()[i] = glm::vec3(static_cast<float>(i), 0.5f, 2.0f);
    }
    return v;
}

void expectSame(const Volume& a, const Volume& b) {
    EXPECT_EQ(a.dust.dims(), b.dust.dims());
    EXPECT_EQ(a.dust.box(), b.dust.box());
    EXPECT_EQ(a.dust.values(), b.dust.values());
    ASSERT_EQ(a.emission.has_value(), b.emission.has_value());
    if (a.emission) {
        EXPECT_EQ(a.emission->values(), b.emission->values());
    }
}

TEST_F(VolumeFiles, VdbRoundTrip) {
    const Volume v = testVolume(true);
    writeVolume(path("v.vdb"), v);
    expectSame(readVolume(path("v.vdb")), v);
    const Volume dustOnly = testVolume(false);
    writeVolume(path("d.vdb"), dustOnly);
    expectSame(readVolume(path("d.vdb")), dustOnly);
}

TEST_F(VolumeFiles, RawRoundTripAndSidecar) {
    const Volume v = testVolume(true);
    writeVolume(path("n.json"), v);
    EXPECT_TRUE(fs::exists(path("n.raw")));
    EXPECT_TRUE(fs::exists(path("n.emission.raw")));
    EXPECT_EQ(fs::file_size(path("n.raw")), 6u * 4u * 3u * 4u);
    expectSame(readVolume(path("n.json")), v);
    expectSame(readVolume(path("n.raw")), v);  // the .raw finds its sidecar
    // The box can be overridden.
    VolumeReadOptions o;
    o.box = Box{{0, 0, 0}, {6, 4, 3}};
    EXPECT_EQ(readVolume(path("n.json"), o).dust.box(), *o.box);
}

TEST_F(VolumeFiles, ThirdPartyVdbGrids) {
    // As Houdini writes a fog volume: zero voxels are inactive; the active bounding box places
    // the dense volume; `emission` (float) times `Cd` (vec3) is the RGB emission.
    DustGrid density({8, 8, 8}, Box{{0, 0, 0}, {4, 4, 4}}, k_budget);
    Grid<float> emission({8, 8, 8}, density.box(), k_budget);
    EmissionGrid cd({8, 8, 8}, density.box(), k_budget);
    for (int k = 2; k < 6; ++k)
        for (int j = 1; j < 7; ++j)
            for (int i = 3; i < 5; ++i) {
                density.at(i, j, k) = 1.0f + static_cast<float>(i);
                emission.at(i, j, k) = 2.0f;
                cd.at(i, j, k) = glm::vec3(0.5f, 0.25f, 1.0f);
            }
    writeVdbGrids(path("h.vdb"),
                  {{"density", &density}, {"emission", &emission}, {"Cd", nullptr, &cd}}, false);
    const Volume v = readVolume(path("h.vdb"));
    EXPECT_EQ(v.dust.dims(), (GridDims{2, 6, 4}));
    EXPECT_EQ(v.dust.box().origin, glm::dvec3(1.5, 0.5, 1.0));  // voxel (3, 1, 2)'s min corner
    EXPECT_EQ(v.dust.box().size, glm::dvec3(1.0, 3.0, 2.0));
    EXPECT_EQ(v.dust.at(1, 0, 0), 5.0f);
    ASSERT_TRUE(v.emission.has_value());
    EXPECT_EQ(v.emission->at(0, 3, 2), glm::vec3(1.0f, 0.5f, 2.0f));
    // Cd alone is the emission colour.
    writeVdbGrids(path("cd.vdb"), {{"density", &density}, {"Cd", nullptr, &cd}}, false);
    EXPECT_EQ(readVolume(path("cd.vdb")).emission->at(1, 1, 1), glm::vec3(0.5f, 0.25f, 1.0f));
}

TEST_F(VolumeFiles, VdbErrors) {
    EXPECT_EQ(errorOf([&] { readVolume(path("missing.vdb")); }),
              path("missing.vdb").string() + ": no such file");
    writeFileAtomically(path("text.vdb"), "not a vdb file\n");
    EXPECT_NE(errorOf([&] {
                  readVolume(path("text.vdb"));
              }).find(path("text.vdb").string() + ": not a readable OpenVDB file"),
              std::string::npos);
    const Volume v = testVolume(true);
    writeVdbGrids(path("temp.vdb"), {{"temperature", &v.dust}, {"flames", &v.dust}}, false);
    EXPECT_EQ(errorOf([&] { readVolume(path("temp.vdb")); }),
              path("temp.vdb").string() +
                  ": no grid named 'density' (the file has: flames, temperature)");
    writeVdbGrids(path("vec.vdb"), {{"density", nullptr, &*v.emission}}, true);
    EXPECT_EQ(errorOf([&] { readVolume(path("vec.vdb")); }),
              path("vec.vdb").string() + ": grid 'density' is of type vec3s, expected float");
    writeVdbGrids(path("cd.vdb"), {{"density", &v.dust}, {"Cd", &v.dust}}, true);
    EXPECT_EQ(errorOf([&] { readVolume(path("cd.vdb")); }),
              path("cd.vdb").string() + ": grid 'Cd' is of type float, expected vec3s");
    // NaN and negative values: their count and the first voxel.
    DustGrid bad = v.dust;
    bad.at(1, 2, 0) = std::nanf("");
    bad.at(4, 0, 2) = std::nanf("");
    bad.at(5, 3, 1) = -0.25f;
    writeVdbGrids(path("nan.vdb"), {{"density", &bad}}, true);
    EXPECT_EQ(errorOf([&] { readVolume(path("nan.vdb")); }),
              path("nan.vdb").string() +
                  ": grid 'density': 2 voxels are NaN or infinite, the first at voxel (1, 2, 0); " +
                  path("nan.vdb").string() +
                  ": grid 'density': 1 voxel is negative, the first -0.25 at voxel (5, 3, 1)");
    EXPECT_EQ(errorOf([&] { readVolume(path("v.obj")); }),
              path("v.obj").string() +
                  ": unknown volume format (expected .vdb, or .json/.raw for raw float32 with a "
                  "JSON sidecar)");
}

TEST_F(VolumeFiles, RawErrors) {
    EXPECT_EQ(errorOf([&] { readVolume(path("none.json")); }),
              path("none.json").string() + ": no such file (the JSON sidecar)");
    const Volume v = testVolume(false);
    writeVolume(path("n.json"), v);
    const std::string good = readFile(path("n.json"));
    auto withSidecar = [&](const std::string& text) {
        writeFileAtomically(path("n.json"), text);
        return errorOf([&] { readVolume(path("n.json")); });
    };
    const std::string f = path("n.json").string();
    EXPECT_EQ(withSidecar("{\n  \"dims\": [1, 2,\n}"),
              f + ":3:1: error: invalid JSON: [json.exception.parse_error.101] parse error at "
                  "line 3, column 1: syntax error while parsing value - unexpected '}'; expected "
                  "'[', '{', or a literal");
    std::string typo = good;
    typo.replace(typo.find("\"layout\""), 8, "\"layuot\"");
    EXPECT_EQ(withSidecar(typo), f + ": unknown key 'layuot' (did you mean 'layout'?)");
    std::string noDims = good;
    noDims.replace(noDims.find("\"dims\""), 6, "\"dimz\"");
    EXPECT_EQ(withSidecar(noDims), f + ": unknown key 'dimz' (did you mean 'dims'?)");
    std::string badDims = good;
    badDims.replace(badDims.find("6,"), 2, "-6,");
    EXPECT_EQ(withSidecar(badDims), f + ": 'dims' must be an array of 3 positive integers");
    // A data file of the wrong size.
    writeFileAtomically(path("n.json"), good);
    writeFileAtomically(path("n.raw"), std::string(100, '\0'));
    EXPECT_EQ(
        errorOf([&] { readVolume(path("n.json")); }),
        path("n.raw").string() + ": 100 bytes, but grid 'density' of 6x4x3 x 1 float32 needs 288");
    fs::remove(path("n.raw"));
    EXPECT_EQ(errorOf([&] { readVolume(path("n.json")); }),
              path("n.raw").string() + ": no such file (grid 'density' of the sidecar)");
    // Negative values.
    Volume neg = testVolume(false);
    neg.dust.at(2, 1, 1) = -3.0f;
    writeVolume(path("neg.json"), neg);
    EXPECT_EQ(errorOf([&] { readVolume(path("neg.json")); }),
              path("neg.raw").string() +
                  ": grid 'density': 1 voxel is negative, the first -3 at voxel (2, 1, 1)");
}

// The issue's done-when check, end to end with Debian's vdb_print (libopenvdb-tools).
TEST_F(VolumeFiles, GeneratedNebulaListedByVdbPrint) {
    scene::DustGeneratorRecipe r;
    r.resolution = 32;
    r.seed = 4;
    const Box box{{-4, -2, -4}, {8, 4, 8}};
    Volume v;
    v.dust = generateNebula(r, box, 2.0, k_budget);
    const fs::path file = path("nebula.vdb");
    writeVolume(file, v);
    const Volume back = readVolume(file);
    expectSame(back, v);

    const char* tool = "/usr/bin/vdb_print";
    ASSERT_TRUE(fs::exists(tool)) << tool
                                  << " is missing: install libopenvdb-tools "
                                     "(scripts/debian-packages.txt lists it)";
    const std::string cmd = std::string(tool) + " -l '" + file.string() + "' 2>&1";
    FILE* pipe = popen(cmd.c_str(), "r");
    ASSERT_NE(pipe, nullptr);
    std::string out;
    char buf[4096];
    while (std::size_t n = fread(buf, 1, sizeof buf, pipe)) out.append(buf, n);
    ASSERT_EQ(pclose(pipe), 0) << out;
    SCOPED_TRACE(out);
    const auto [loIt, hiIt] = std::minmax_element(v.dust.values().begin(), v.dust.values().end());
    const double lo = static_cast<double>(*loIt), hi = static_cast<double>(*hiIt);
    std::smatch m;
    // vdb_print -l prints "Name: density", "Dimensions of active voxels: 32 x 16 x 32",
    // "Min value: ..." and "Max value: ..." (6 significant digits).
    ASSERT_TRUE(std::regex_search(out, m, std::regex(R"(Name:\s*density\n)")));
    ASSERT_TRUE(std::regex_search(
        out, m, std::regex(R"(Dimensions of active voxels:\s*32\s*x\s*16\s*x\s*32)")));
    ASSERT_TRUE(std::regex_search(out, m, std::regex(R"(Min value:\s*([-+0-9.eE]+))")));
    EXPECT_NEAR(std::stod(m[1]), lo, 1e-5 * hi);
    ASSERT_TRUE(std::regex_search(out, m, std::regex(R"(Max value:\s*([-+0-9.eE]+))")));
    EXPECT_NEAR(std::stod(m[1]), hi, 1e-5 * hi);
}

}  // namespace
}  // namespace dustdome::volumes
