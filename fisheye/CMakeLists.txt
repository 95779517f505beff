# dustdome_fisheye: domemaster conventions, cube maps, cube-to-fisheye resampling.
dustdome_add_library(fisheye src/domemaster.cpp src/cube.cpp src/resample.cpp src/gpu_resample.cpp)
dustdome_embed_files(dustdome_fisheye NAMESPACE fisheye_shaders ROOT shaders
  FILES shaders/fisheye/domemaster.glsl shaders/fisheye/resample.comp)
target_link_libraries(dustdome_fisheye PUBLIC dustdome_base dustdome_image dustdome_gl glm::glm
                      PRIVATE TBB::tbb dustdome_warnings dustdome_opt)

if(DUSTDOME_BUILD_TESTS)
  dustdome_add_test(NAME fisheye_tests SOURCES tests/domemaster_test.cpp tests/resample_test.cpp
                    tests/nonfinite_test.cpp LIBS dustdome_fisheye)
  dustdome_add_test(NAME fisheye_gpu_tests SOURCES tests/gpu_resample_test.cpp
                    LIBS dustdome_fisheye LABELS gl)
endif()
