# dustdome_render: the ray-caster of paper 000 sections 4-5. A CPU reference in double precision
# (the truth for the tests, and the fallback without GL) and the GPU path on OpenGL 4.5 compute.
dustdome_add_library(render src/render_scene.cpp src/view.cpp src/cpu_renderer.cpp src/channel_table.cpp
  src/gpu_renderer.cpp src/bench.cpp src/scene_preparer.cpp src/cube_render.cpp src/auto_quality.cpp)
dustdome_embed_files(dustdome_render NAMESPACE render_shaders ROOT shaders
  FILES shaders/render/march.comp shaders/render/trivial_march.comp)
target_link_libraries(dustdome_render
  PUBLIC dustdome_base dustdome_image dustdome_gl dustdome_optics dustdome_volumes dustdome_scene glm::glm
  PRIVATE TBB::tbb dustdome_warnings dustdome_opt)

if(DUSTDOME_BUILD_TESTS)
  dustdome_add_test(NAME render_tests
    SOURCES tests/test_scenes.cpp tests/cpu_renderer_test.cpp tests/gpu_renderer_test.cpp tests/channel_table_test.cpp
            tests/scene_preparer_test.cpp
    LIBS dustdome_render TBB::tbb LABELS gl)
endif()
