# dustdome_preview: the live dome preview (issue [preview]): a GLFW window showing the frame
# rendered by the frame pipeline (sequence::FrameRenderer) on the GPU, through OCIO's GPU shader; transport, parameter
# overrides, a free camera whose keys are written into the show file, hot reload.
pkg_check_modules(GLFW REQUIRED IMPORTED_TARGET glfw3)
pkg_check_modules(LIBYAML REQUIRED IMPORTED_TARGET yaml-0.1)

dustdome_add_library(preview src/show_edit.cpp src/camera_import.cpp src/parameters.cpp src/playback.cpp
  src/display.cpp src/app.cpp src/bench.cpp)
# The default --shader-dir: this source tree, when it is there (hot reload while developing).
target_compile_definitions(dustdome_preview PRIVATE DUSTDOME_PREVIEW_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
dustdome_embed_files(dustdome_preview NAMESPACE preview_shaders ROOT shaders
  FILES shaders/preview/fullscreen.vert shaders/preview/display.frag
        shaders/preview/overlay.vert shaders/preview/overlay.frag)
target_link_libraries(dustdome_preview
  PUBLIC dustdome_base dustdome_gl dustdome_render dustdome_fisheye dustdome_color dustdome_timeline
         dustdome_scene dustdome_image dustdome_sequence glm::glm
  PRIVATE PkgConfig::GLFW PkgConfig::LIBYAML PkgConfig::OCIO dustdome_warnings dustdome_opt)

if(DUSTDOME_BUILD_TESTS)
  dustdome_add_test(NAME preview_tests SOURCES tests/show_edit_test.cpp tests/playback_test.cpp tests/camera_import_test.cpp
                    LIBS dustdome_preview)
  dustdome_add_test(NAME preview_gl_tests SOURCES tests/display_test.cpp
                    LIBS dustdome_preview
                    LABELS gl)
endif()

# The window tests need an X server: CTest runs them under a private Xvfb (run_under_xvfb.sh).
if(DUSTDOME_BUILD_TESTS)
  add_executable(preview_window_tests tests/window_test.cpp)
  target_link_libraries(preview_window_tests PRIVATE dustdome_preview dustdome_optics GTest::gtest
                        GTest::gtest_main dustdome_test_support PkgConfig::GLFW dustdome_warnings
                        dustdome_opt)
  # No find_program: without Xvfb the script fails with the shell's "Xvfb: not found" as its log.
  add_test(NAME Preview.WindowUnderXvfb
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/tests/run_under_xvfb.sh
                   $<TARGET_FILE:preview_window_tests>
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(Preview.WindowUnderXvfb PROPERTIES LABELS gl TIMEOUT 300)
endif()
