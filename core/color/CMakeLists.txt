# dustdome_color: color management with OpenColorIO.
add_library(dustdome_color src/ocio.cpp)
add_library(dustdome::color ALIAS dustdome_color)
target_include_directories(dustdome_color PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(dustdome_color PUBLIC dustdome_base
                      PRIVATE PkgConfig::OCIO dustdome_warnings dustdome_opt)
set_target_properties(dustdome_color PROPERTIES EXPORT_NAME color)
install(TARGETS dustdome_color EXPORT dustdomeTargets)
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

if(DUSTDOME_BUILD_TESTS)
  dustdome_add_test(NAME color_tests SOURCES tests/ocio_test.cpp LIBS dustdome_color)
endif()
