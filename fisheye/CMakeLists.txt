# dustdome_fisheye: domemaster conventions, cube maps, cube-to-fisheye resampling.
add_library(dustdome_fisheye src/domemaster.cpp src/cube.cpp src/resample.cpp)
add_library(dustdome::fisheye ALIAS dustdome_fisheye)
target_include_directories(dustdome_fisheye PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(dustdome_fisheye PUBLIC dustdome_base dustdome_image glm::glm
                      PRIVATE TBB::tbb dustdome_warnings dustdome_opt)
set_target_properties(dustdome_fisheye PROPERTIES EXPORT_NAME fisheye)
install(TARGETS dustdome_fisheye EXPORT dustdomeTargets)
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

if(DUSTDOME_BUILD_TESTS)
  dustdome_add_test(NAME fisheye_tests SOURCES tests/domemaster_test.cpp tests/resample_test.cpp
                    LIBS dustdome_fisheye)
endif()
