# dustdome_volumes: dust and emission grids placed by boxes, the nebula generator, OpenVDB and raw
# volume files, axisymmetric volumes, the mip pyramid and per-star illumination depths.
# OpenVDB (Debian's libopenvdb-dev; it needs Boost's headers and Imath) is private to
# src/vdb_io.cpp: consumers see none of its headers. Under scripts/sanitize (DUSTDOME_SANITIZE)
# vdb_io.cpp is compiled without instrumentation: instrumented, OpenVDB's templates took 400 s
# to compile on the 2-core machine, and what it holds runs in the contained child (OpenVDB's
# reader, itself not instrumented) or writes files; the parent's side of reading (vdb_read.cpp,
# vdb_header.cpp) is instrumented.
find_path(DUSTDOME_OPENVDB_INCLUDE_DIR openvdb/openvdb.h REQUIRED)
find_library(DUSTDOME_OPENVDB_LIBRARY openvdb REQUIRED)
find_package(Imath CONFIG REQUIRED)
find_package(nlohmann_json 3 CONFIG REQUIRED)

dustdome_add_library(volumes
  src/axisymmetric.cpp src/generator.cpp src/grid.cpp src/illumination.cpp src/perlin.cpp
  src/pyramid.cpp src/raw_io.cpp src/vdb_header.cpp src/vdb_io.cpp src/vdb_read.cpp
  src/volume_io.cpp)
# OpenVDB's headers are third-party: include them as system headers so that our warning flags
# (-Wshadow, -Wold-style-cast, ...) do not fire inside them.
target_include_directories(dustdome_volumes SYSTEM PRIVATE ${DUSTDOME_OPENVDB_INCLUDE_DIR})
option(DUSTDOME_SANITIZE "This build is instrumented by sanitizers (scripts/sanitize)" OFF)
if(DUSTDOME_SANITIZE)
  set_source_files_properties(src/vdb_io.cpp PROPERTIES COMPILE_OPTIONS "-fno-sanitize=all")
endif()
target_link_libraries(dustdome_volumes
  PUBLIC dustdome_base dustdome_scene glm::glm
  PRIVATE ${DUSTDOME_OPENVDB_LIBRARY} Imath::Imath TBB::tbb nlohmann_json::nlohmann_json
          dustdome_warnings dustdome_opt)

if(DUSTDOME_BUILD_TESTS)
  dustdome_add_test(NAME volumes_tests
    SOURCES tests/volumes_test.cpp tests/illumination_test.cpp tests/volume_io_test.cpp
            tests/hostile_volumes_test.cpp
    LIBS dustdome_volumes TBB::tbb)
  # Writes the sparse VDB fixtures of tests/data/bad (on demand only; see the source).
  add_executable(make_bad_vdb_fixtures EXCLUDE_FROM_ALL tests/make_bad_vdb_fixtures.cpp)
  target_include_directories(make_bad_vdb_fixtures SYSTEM PRIVATE ${DUSTDOME_OPENVDB_INCLUDE_DIR})
  target_link_libraries(make_bad_vdb_fixtures PRIVATE ${DUSTDOME_OPENVDB_LIBRARY} Imath::Imath
                        TBB::tbb)
  add_custom_target(volumes_bad_fixtures DEPENDS make_bad_vdb_fixtures)
endif()
