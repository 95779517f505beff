# timeline/: show files and the keyframed timeline engine (issue [timeline]).
# Parses and validates show files (libyaml) against the parameter declarations in schema.cpp and
# evaluates the scene state (core/scene) at any frame. No GL.
dustdome_add_library(timeline
  src/curve.cpp src/docs.cpp src/schema.cpp src/show.cpp src/yaml_document.cpp)
# Show files are read with libyaml (Debian libyaml-dev; see src/yaml_document.h for why not
# yaml-cpp).
pkg_check_modules(LIBYAML REQUIRED IMPORTED_TARGET yaml-0.1)
# Only header-only parts of core/optics are used: the spectral-type table (spectral_types.h)
# and the extinction laws' R_V range (extinction.h).
target_include_directories(dustdome_timeline PRIVATE ${PROJECT_SOURCE_DIR}/core/optics/include)
target_link_libraries(dustdome_timeline PUBLIC dustdome_scene dustdome_base glm::glm
                      PRIVATE PkgConfig::LIBYAML dustdome_warnings dustdome_opt)

# The CLI tests need the whole dustdome binary; scripts/sanitize builds timeline_tests without
# them (it builds the parsers and volume I/O only).
option(DUSTDOME_CLI_TESTS "Build the tests that run the dustdome binary" ON)
if(DUSTDOME_BUILD_TESTS)
  set(_cli_tests)
  if(DUSTDOME_CLI_TESTS)
    set(_cli_tests tests/cli_test.cpp)
  endif()
  dustdome_add_test(NAME timeline_tests
    SOURCES tests/curve_test.cpp tests/show_test.cpp tests/bad_input_test.cpp
            tests/hostile_show_test.cpp ${_cli_tests}
    LIBS dustdome_timeline)
  target_include_directories(timeline_tests PRIVATE ${PROJECT_SOURCE_DIR}/core/optics/include)
  if(DUSTDOME_CLI_TESTS)
    # The CLI test runs the built dustdome binary.
    add_dependencies(timeline_tests dustdome)
    target_compile_definitions(timeline_tests PRIVATE DUSTDOME_EXE="$<TARGET_FILE:dustdome>")
  endif()
endif()
