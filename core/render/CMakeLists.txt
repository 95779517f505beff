# dustdome_render: the ray-caster of paper 000 sections 4-5. A CPU reference in double precision
# (the truth for the tests, and the fallback without GL) and the GPU path on OpenGL 4.5 compute.
dustdome_add_library(render src/render_scene.cpp src/view.cpp src/cpu_renderer.cpp src/channel_table.cpp
  src/gpu_renderer.cpp src/bench.cpp src/scene_preparer.cpp src/auto_quality.cpp
  src/lit_volume.cpp src/multiple_scattering.cpp src/star_image.cpp src/sky_image.cpp src/gpu_point_images.cpp)
dustdome_embed_files(dustdome_render NAMESPACE render_shaders ROOT shaders
  FILES shaders/render/march.comp shaders/render/march_shared.glsl shaders/render/rays.glsl
        shaders/render/star_light.glsl shaders/render/star_psf.glsl shaders/render/bake.comp shaders/render/trivial_march.comp
        shaders/render/point_images.comp shaders/render/linear_point_rays.glsl shaders/render/multiple_source.glsl
        shaders/render/add_image.comp shaders/render/multires.comp shaders/render/background.comp)
target_link_libraries(dustdome_render
  PUBLIC dustdome_base dustdome_image dustdome_gl dustdome_optics dustdome_volumes dustdome_scene glm::glm
  PRIVATE TBB::tbb dustdome_warnings dustdome_opt)
# What the CPU reference shares with march.comp is GLSL that the C++ compiles too
# (shaders/render/march_shared.glsl).
target_include_directories(dustdome_render PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/shaders
                           ${PROJECT_SOURCE_DIR}/core/gl/shaders)

if(DUSTDOME_BUILD_TESTS)
  # Small scenes and the GPU/CPU agreement bound, for the ray-caster's tests here and for the
  # domemaster views' in fisheye/.
  add_library(dustdome_render_testing STATIC tests/test_scenes.cpp tests/gpu_agreement.cpp)
  target_include_directories(dustdome_render_testing PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  target_link_libraries(dustdome_render_testing PUBLIC dustdome_render GTest::gtest
                        PRIVATE dustdome_warnings dustdome_opt)
  dustdome_add_test(NAME render_tests
    SOURCES tests/cpu_renderer_test.cpp tests/gpu_renderer_test.cpp tests/channel_table_test.cpp
            tests/scene_preparer_test.cpp tests/star_image_test.cpp tests/multiple_scattering_test.cpp
    LIBS dustdome_render dustdome_render_testing TBB::tbb LABELS gl)
endif()
