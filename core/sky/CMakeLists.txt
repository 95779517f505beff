# dustdome_sky: the real sky behind the nebula (issue 23; docs/sky.md). The star catalog's
# binary file, its converter from Debian's kstars-data, and each star's direction, flux and
# colour. A catalog to V = 6.5 is converted at build time from the installed kstars-data
# (scripts/setup installs it) and embedded, so that a show needs nothing installed to run.
dustdome_add_library(sky src/catalog.cpp src/sky.cpp src/builtin.cpp)
target_link_libraries(dustdome_sky PUBLIC dustdome_base dustdome_optics glm::glm
                      PRIVATE dustdome_warnings dustdome_opt)

set(DUSTDOME_KSTARS_CATALOG "/usr/share/kstars/stars.dat" CACHE FILEPATH
    "kstars-data's star catalog, converted at build time into the embedded sky (docs/sky.md)")
if(NOT EXISTS "${DUSTDOME_KSTARS_CATALOG}")
  message(FATAL_ERROR "${DUSTDOME_KSTARS_CATALOG} is missing: the embedded sky is converted from "
                      "Debian's kstars-data; run scripts/setup (or apt-get install kstars-data)")
endif()
add_executable(dustdome_sky_builtin tools/make_builtin.cpp src/catalog.cpp)
target_include_directories(dustdome_sky_builtin PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(dustdome_sky_builtin PRIVATE dustdome_base dustdome_warnings dustdome_opt)
set(_sky_data ${CMAKE_CURRENT_BINARY_DIR}/sky_data)
add_custom_command(
  OUTPUT ${_sky_data}/builtin.ddstars
  COMMAND ${CMAKE_COMMAND} -E make_directory ${_sky_data}
  COMMAND dustdome_sky_builtin "${DUSTDOME_KSTARS_CATALOG}" 6.5 ${_sky_data}/builtin.ddstars
  DEPENDS dustdome_sky_builtin "${DUSTDOME_KSTARS_CATALOG}"
  COMMENT "Converting the built-in sky (V <= 6.5) from kstars-data"
  VERBATIM)
dustdome_embed_files(dustdome_sky NAMESPACE sky_data ROOT ${_sky_data} FILES ${_sky_data}/builtin.ddstars)

if(DUSTDOME_BUILD_TESTS)
  dustdome_add_test(NAME sky_tests SOURCES tests/sky_test.cpp LIBS dustdome_sky dustdome_optics)
endif()
