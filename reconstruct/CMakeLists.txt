# dustdome_reconstruct: axisymmetric reconstruction of planetary nebulae from two images
# (paper 001; docs/reconstruct.md).
find_package(Eigen3 3.3 CONFIG REQUIRED)
# LBFGSpp (liblbfgspp-dev) is header-only, in /usr/include: LBFGSB.h.
find_path(DUSTDOME_LBFGSPP_INCLUDE_DIR LBFGSB.h REQUIRED)
pkg_check_modules(CFITSIO REQUIRED IMPORTED_TARGET cfitsio)

dustdome_add_library(reconstruct src/forward_model.cpp src/optimizer.cpp src/inputs.cpp src/outputs.cpp)
target_link_libraries(dustdome_reconstruct
  PUBLIC dustdome_base dustdome_volumes dustdome_optics dustdome_image glm::glm
  PRIVATE TBB::tbb $<BUILD_INTERFACE:Eigen3::Eigen> PkgConfig::CFITSIO
          dustdome_warnings dustdome_opt)
target_include_directories(dustdome_reconstruct SYSTEM PRIVATE ${DUSTDOME_LBFGSPP_INCLUDE_DIR})

if(DUSTDOME_BUILD_TESTS)
  dustdome_add_test(NAME reconstruct_tests
    SOURCES tests/forward_model_test.cpp tests/optimizer_test.cpp tests/io_test.cpp tests/inputs_stats_test.cpp
            tests/hostile_inputs_test.cpp tests/independent_model.cpp tests/test_set_test.cpp
    LIBS dustdome_reconstruct dustdome_render dustdome_timeline PkgConfig::CFITSIO TBB::tbb)
endif()

if(DUSTDOME_BUILD_TESTS)
  add_test(NAME Reconstruct.CommandEndToEnd
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/tests/cli_test.sh $<TARGET_FILE:dustdome>
                   ${CMAKE_CURRENT_BINARY_DIR}/cli_test)
  set_tests_properties(Reconstruct.CommandEndToEnd PROPERTIES LABELS integration TIMEOUT 300)
endif()
