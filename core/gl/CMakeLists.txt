# dustdome_gl: the headless OpenGL 4.5 context (EGL), shader assembly with #include and #line,
# and RAII GL objects. libepoxy loads both EGL and GL.
dustdome_add_library(gl src/context.cpp src/shader.cpp)
dustdome_embed_files(dustdome_gl NAMESPACE gl_shaders ROOT shaders
  FILES shaders/common/constants.glsl shaders/common/shared.glsl shaders/gl/smoke.comp)
target_link_libraries(dustdome_gl PUBLIC dustdome_base PkgConfig::EPOXY
                      PRIVATE dustdome_warnings dustdome_opt)

if(DUSTDOME_BUILD_TESTS)
  dustdome_add_test(NAME gl_tests SOURCES tests/gl_test.cpp tests/shader_test.cpp
                    LIBS dustdome_gl LABELS gl)
  dustdome_embed_files(gl_tests NAMESPACE gl_test_shaders ROOT tests/shaders
    FILES tests/shaders/broken.comp tests/shaders/broken_include.comp
          tests/shaders/common/helper_with_error.glsl)
endif()
