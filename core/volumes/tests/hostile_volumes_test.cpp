// Hostile and broken volume files (issue 18): each case crashed, hung, allocated without bound or
// failed with an unnamed std::bad_alloc before; now each is refused with its file's name and
// an exact message, before anything large is allocated. The files are written by dustdome, then
// cut or patched as an attacker would, or are fixtures in data/bad (those only OpenVDB's own
// writer makes come from make_bad_vdb_fixtures.cpp).
#include "dustdome/base/atomic_file.h"
#include "dustdome/volumes/vdb_header.h"
#include "dustdome/volumes/volume_io.h"

#include "dustdome/testing/error_of.h"
#include "dustdome/testing/scratch.h"

#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <string>

namespace dustdome::volumes {
namespace {

namespace fs = std::filesystem;
using dustdome::testing::errorOf;

const MemoryBudget k_budget(std::uint64_t{4} << 30);

// Overwrites the 12 bytes of vec3i metadata `name` in a file dustdome or OpenVDB wrote.
void patchVec3i(const fs::path& file, const std::string& name, int x, int y, int z) {
    std::string bytes = readFile(file);
    // name (uint32 length + bytes), type "vec3i" (uint32 length + 5 bytes), uint32 size 12.
    const std::size_t at = bytes.find(name + std::string("\x05\0\0\0vec3i\x0c\0\0\0", 13));
    ASSERT_NE(at, std::string::npos) << name << " not found in " << file;
    const int v[3] = {x, y, z};
    std::memcpy(bytes.data() + at + name.size() + 13, v, sizeof v);
    writeFileAtomically(file, bytes);
}

class HostileVolumes : public ::testing::Test {
protected:
    dustdome::testing::Scratch scratch{
        "volumes", ::testing::UnitTest::GetInstance()->current_test_info()->name()};
    fs::path path(const std::string& name) const { return scratch.dir / name; }
};

TEST(GridDims, VoxelCountSaturatesInsteadOfWrappingToZero) {
    // 2^22 * 2^22 * 2^20 = 2^64 wrapped to 0 and passed every memory budget.
    const GridDims huge{1 << 22, 1 << 22, 1 << 20};
    EXPECT_EQ(huge.voxelCount(), SIZE_MAX);
    EXPECT_EQ(huge.bytes(4), SIZE_MAX);
    EXPECT_EQ((GridDims{3, 4, 5}.bytes(12)), 720u);
    EXPECT_EQ(errorOf([&] { DustGrid(huge, Box{}, k_budget, "density"); }),
              "volume 'density' (4194304x4194304x1048576 float32) needs 16.0 EiB, more "
              "than the memory budget of 4.0 GiB; lower the resolution or raise the budget "
              "(--memory-budget)");
}

TEST_F(HostileVolumes, DimsMetadataThatOverflowIsRefusedBeforeOpenVdbReadsTheFile) {
    Volume v;
    v.dust = DustGrid({4, 4, 4}, Box{}, k_budget, "density");
    v.dust.values().assign(v.dust.values().size(), 1.0f);
    const fs::path file = path("dims.vdb");
    writeVdb(file, v);
    patchVec3i(file, "dustdome_dims", 1 << 22, 1 << 22, 1 << 20);
    EXPECT_EQ(errorOf([&] { readVdb(file, {.budget = k_budget}); }),
              file.string() +
                  ": volume (4194304x4194304x1048576 float32) needs 16.0 EiB, more than "
                  "the memory budget of 4.0 GiB; lower the resolution or raise the budget "
                  "(--memory-budget)");
    patchVec3i(file, "dustdome_dims", 0, -1, 5);
    EXPECT_EQ(errorOf([&] { readVdb(file, {.budget = k_budget}); }),
              file.string() +
                  ": grid 'density' (dustdome_dims metadata) spans 0x-1x5 voxels; every edge "
                  "must be 1 to 2147483647");
}

TEST_F(HostileVolumes, ARawSidecarIsCheckedAgainstItsDataFileBeforeAllocating) {
    // 4000^3 float32 (256 GB) beside a 32-byte file, with a budget that allows it: the grid was
    // allocated first (std::bad_alloc here; 600^3 took 19 s and 0.96 GB to refuse).
    writeFileAtomically(path("big.raw"), std::string(32, '\0'));
    writeFileAtomically(
        path("big.json"),
        R"({"format": "dustdome-raw-volume", "version": 1, "dims": [4000, 4000, 4000],
                            "box": {"origin": [0, 0, 0], "size": [1, 1, 1]},
                            "grids": {"density": {"file": "big.raw", "components": 1}}})");
    const MemoryBudget huge(std::uint64_t{1} << 40);
    EXPECT_EQ(errorOf([&] { readVolume(path("big.json"), {.budget = huge}); }),
              path("big.raw").string() +
                  ": 32 bytes, but grid 'density' of 4000x4000x4000 x 1 float32 needs "
                  "256000000000");
}

TEST_F(HostileVolumes, AGridTheMachineCannotGiveIsAnErrorNamingTheFile) {
    // A budget larger than the machine (--memory-budget 8192): the allocation itself fails;
    // it escaped as "internal error: std::bad_alloc" with no file named.
    Volume v;
    v.dust = DustGrid({2, 2, 2}, Box{}, k_budget, "density");
    const fs::path file = path("vast.vdb");
    writeVdb(file, v);
    patchVec3i(file, "dustdome_dims", 1 << 14, 1 << 14, 1 << 14);  // 16 TiB of float32
    const MemoryBudget huge(std::uint64_t{1} << 50);
    EXPECT_EQ(errorOf([&] { readVdb(file, {.budget = huge}); }),
              file.string() +
                  ": volume 'density' (16384x16384x16384 float32) needs 16.0 TiB, which this "
                  "machine could not allocate (the memory budget is 1.0 PiB)");
}

TEST_F(HostileVolumes, ATruncatedFileIsRefusedByItsHeader) {
    Volume v;
    v.dust = DustGrid({16, 16, 16}, Box{}, k_budget, "density");
    for (std::size_t i = 0; i < v.dust.values().size(); ++i)
        v.dust.values()[i] = float(i % 13) * 0.25f;
    const fs::path file = path("cut.vdb");
    writeVdb(file, v);
    std::string bytes = readFile(file);
    const std::size_t full = bytes.size();
    bytes.resize(full - 22);  // the issue's case: OpenVDB's blosc reader corrupted the heap
    writeFileAtomically(file, bytes);
    EXPECT_EQ(errorOf([&] { readVdb(file, {.budget = k_budget}); }),
              file.string() + ": truncated: grid 'density' ends at byte " + std::to_string(full) +
                  ", but the file has " + std::to_string(full - 22) + " bytes");
}

// core/volumes/tests/data/bad/NAME.vdb (or .json) must fail with exactly NAME.err (as the show
// fixtures of timeline/tests/data/bad; STYLE.md). heap_corruption.vdb, memory_bomb.vdb and
// cpu_loop.vdb are a 16^3 nebula from `dustdome generate` with a few bytes of its topology
// changed by a mutation fuzzer: OpenVDB's reader aborts on the first ("malloc(): corrupted top
// size"), grew to 9 GB in 20 s on the second and loops on the third; all ran inside the render's
// process before. voxels_*.vdb hold two active voxels far apart (make_bad_vdb_fixtures.cpp):
// their bounding box overflowed CoordBBox::dim() and GridDims::voxelCount(), and OpenVDB's
// copyToDense wrote through a null buffer.
TEST(HostileVolumeFixtures, EveryFixtureYieldsItsExactError) {
    int count = 0;
    for (const auto& entry : fs::directory_iterator("core/volumes/tests/data/bad")) {
        const std::string ext = entry.path().extension().string();
        if (ext != ".vdb" && ext != ".json") continue;
        ++count;
        fs::path expectedFile = entry.path();
        expectedFile.replace_extension(".err");
        ASSERT_TRUE(fs::exists(expectedFile)) << expectedFile << " is missing";
        std::string expected = readFile(expectedFile);
        while (!expected.empty() && expected.back() == '\n') expected.pop_back();
        EXPECT_EQ(errorOf([&] { readVolume(entry.path().string(), {.budget = k_budget}); }),
                  expected)
            << entry.path();
    }
    EXPECT_GE(count, 9);
}

}  // namespace
}  // namespace dustdome::volumes
