# dustdome_volumes: dust and emission grids placed by boxes, the nebula generator, OpenVDB and raw
# volume files, axisymmetric volumes, the mip pyramid and per-star illumination depths.
# OpenVDB (Debian's libopenvdb-dev; it needs Boost's headers and Imath) is private to
# src/vdb_io.cpp: consumers see none of its headers.
find_path(DUSTDOME_OPENVDB_INCLUDE_DIR openvdb/openvdb.h REQUIRED)
find_library(DUSTDOME_OPENVDB_LIBRARY openvdb REQUIRED)
find_package(Imath CONFIG REQUIRED)
find_package(nlohmann_json 3 CONFIG REQUIRED)

dustdome_add_library(volumes
  src/axisymmetric.cpp src/generator.cpp src/grid.cpp src/illumination.cpp src/perlin.cpp
  src/pyramid.cpp src/raw_io.cpp src/vdb_header.cpp src/vdb_io.cpp src/volume_io.cpp)
# OpenVDB's headers are third-party: include them as system headers so that our warning flags
# (-Wshadow, -Wold-style-cast, ...) do not fire inside them.
target_include_directories(dustdome_volumes SYSTEM PRIVATE ${DUSTDOME_OPENVDB_INCLUDE_DIR})
target_link_libraries(dustdome_volumes
  PUBLIC dustdome_base dustdome_scene glm::glm
  PRIVATE ${DUSTDOME_OPENVDB_LIBRARY} Imath::Imath TBB::tbb nlohmann_json::nlohmann_json
          dustdome_warnings dustdome_opt)

if(DUSTDOME_BUILD_TESTS)
  dustdome_add_test(NAME volumes_tests
    SOURCES tests/volumes_test.cpp tests/illumination_test.cpp tests/volume_io_test.cpp
            tests/hostile_volumes_test.cpp
    LIBS dustdome_volumes TBB::tbb ${DUSTDOME_OPENVDB_LIBRARY} Imath::Imath)
  # The hostile-file tests write third-party VDB files with OpenVDB itself.
  target_include_directories(volumes_tests SYSTEM PRIVATE ${DUSTDOME_OPENVDB_INCLUDE_DIR})
endif()
