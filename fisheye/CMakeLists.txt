# dustdome_fisheye: domemaster conventions, cube maps, cube-to-fisheye resampling.
add_library(dustdome_fisheye src/domemaster.cpp src/cube.cpp src/resample.cpp src/gpu_resample.cpp)
dustdome_embed_files(dustdome_fisheye NAMESPACE fisheye_shaders ROOT shaders
  FILES shaders/fisheye/domemaster.glsl shaders/fisheye/resample.comp)
add_library(dustdome::fisheye ALIAS dustdome_fisheye)
target_include_directories(dustdome_fisheye PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(dustdome_fisheye PUBLIC dustdome_base dustdome_image dustdome_gl glm::glm
                      PRIVATE TBB::tbb dustdome_warnings dustdome_opt)
set_target_properties(dustdome_fisheye PROPERTIES EXPORT_NAME fisheye)
install(TARGETS dustdome_fisheye EXPORT dustdomeTargets)
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

if(DUSTDOME_BUILD_TESTS)
  dustdome_add_test(NAME fisheye_tests SOURCES tests/domemaster_test.cpp tests/resample_test.cpp
                    tests/nonfinite_test.cpp LIBS dustdome_fisheye)
  dustdome_add_test(NAME fisheye_gpu_tests SOURCES tests/gpu_resample_test.cpp
                    LIBS dustdome_fisheye LABELS gl)
endif()
