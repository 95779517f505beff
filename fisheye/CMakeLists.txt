# dustdome_fisheye: domemaster conventions, cube maps, cube-to-fisheye resampling.
dustdome_add_library(fisheye src/domemaster.cpp src/domemaster_rays.cpp src/cube.cpp src/resample.cpp
  src/gpu_resample.cpp src/guides.cpp src/dome_interior.cpp)
dustdome_embed_files(dustdome_fisheye NAMESPACE fisheye_shaders ROOT shaders
  FILES shaders/fisheye/domemaster_mapping.glsl shaders/fisheye/domemaster.glsl
        shaders/fisheye/domemaster_rays.glsl shaders/fisheye/resample.comp
        shaders/fisheye/dome_interior.glsl)
target_link_libraries(dustdome_fisheye PUBLIC dustdome_base dustdome_image dustdome_gl dustdome_render glm::glm
                      PRIVATE TBB::tbb dustdome_warnings dustdome_opt)
# The mapping is GLSL that the C++ compiles too (shaders/fisheye/domemaster_mapping.glsl).
target_include_directories(dustdome_fisheye PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/shaders
                           ${PROJECT_SOURCE_DIR}/core/gl/shaders)

if(DUSTDOME_BUILD_TESTS)
  dustdome_add_test(NAME fisheye_tests SOURCES tests/domemaster_test.cpp tests/resample_test.cpp
                    tests/nonfinite_test.cpp tests/dome_stars_test.cpp tests/dome_sky_test.cpp
                    tests/dome_interior_test.cpp
                    LIBS dustdome_fisheye dustdome_render_testing dustdome_sky)
  dustdome_add_test(NAME fisheye_gpu_tests SOURCES tests/gpu_resample_test.cpp
                    tests/domemaster_rays_test.cpp tests/gpu_point_images_test.cpp
                    LIBS dustdome_fisheye dustdome_render_testing LABELS gl)
endif()
