// Writes the VDB fixtures of data/bad that only OpenVDB's own writer can make (what a third-party
// tool writes: sparse voxels, with or without OpenVDB's statistics metadata). Not part of the
// build: `cmake --build build --target volumes_bad_fixtures`, then run
// `build/bin/make_bad_vdb_fixtures core/volumes/tests/data/bad` to write them again. The test
// binaries need no OpenVDB headers (they compile in seconds instead of minutes).
#include <openvdb/io/File.h>
#include <openvdb/openvdb.h>

#include <cstdio>
#include <string>

namespace {

void write(const std::string& file, std::initializer_list<openvdb::Coord> voxels, bool stats) {
    auto g = openvdb::FloatGrid::create(0.0f);
    g->setName("density");
    for (const openvdb::Coord& c : voxels) g->tree().setValue(c, 1.0f);
    openvdb::io::File f(file);
    f.setGridStatsMetadataEnabled(stats);  // file_bbox_min/max: io::File writes them by default
    f.write({g});
    f.close();
    std::printf("wrote %s\n", file.c_str());
}

}  // namespace

int main(int argc, char** argv) {
    if (argc != 2) {
        std::fprintf(stderr, "usage: make_bad_vdb_fixtures FOLDER\n");
        return 2;
    }
    openvdb::initialize();
    const std::string dir = argv[1];
    // Two voxels 2^31 apart: CoordBBox::dim() overflowed int32 (issue 18).
    write(dir + "/voxels_far_apart.vdb", {{-(1 << 30), 0, 0}, {1 << 30, 0, 0}}, true);
    write(dir + "/voxels_far_apart_unrecorded.vdb", {{-(1 << 30), 0, 0}, {1 << 30, 0, 0}}, false);
    // Edges that fit an int, 2^22 x 2^22 x 2^20 voxels: voxelCount() wrapped to 0, the budget
    // passed and copyToDense wrote through a null buffer (SIGSEGV).
    write(dir + "/voxels_wide_apart_unrecorded.vdb",
          {{0, 0, 0}, {(1 << 22) - 1, (1 << 22) - 1, (1 << 20) - 1}}, false);
    return 0;
}
