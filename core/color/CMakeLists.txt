# dustdome_color: color management with OpenColorIO: the built-in config (config/dustdome.ocio,
# embedded at build time), config selection ($OCIO, --ocio FILE) and CPU processors from the
# working space to EXR delivery spaces and to display views.
dustdome_add_library(color src/ocio.cpp src/config.cpp src/processors.cpp)

# The shipped OCIO config is a file in the tree, embedded as bytes.
dustdome_embed_files(dustdome_color NAMESPACE color_config ROOT config FILES config/dustdome.ocio)

target_link_libraries(dustdome_color PUBLIC dustdome_base dustdome_image
                      PRIVATE PkgConfig::OCIO TBB::tbb dustdome_warnings dustdome_opt)

if(DUSTDOME_BUILD_TESTS)
  dustdome_add_test(NAME color_tests SOURCES tests/ocio_test.cpp tests/processors_test.cpp
                    LIBS dustdome_color)
  # The shipped config must validate with OCIO's own checker, without warnings.
  find_program(DUSTDOME_OCIOCHECK ociocheck REQUIRED)
  add_test(NAME Ocio.ShippedConfigPassesOciocheck
           COMMAND ${DUSTDOME_OCIOCHECK} --iconfig ${CMAKE_CURRENT_SOURCE_DIR}/config/dustdome.ocio)
  set_tests_properties(Ocio.ShippedConfigPassesOciocheck PROPERTIES LABELS unit
                       PASS_REGULAR_EXPRESSION "Validation \\*\\*\n+passed"
                       FAIL_REGULAR_EXPRESSION "WARNING|ERROR")
endif()
