# dustdome_sequence: show → delivered domemaster sequence (issue 7): the frame pipeline
# (FrameRenderer), frame files and their validation (frames.h), `dustdome render` and
# `dustdome bench frame`.
find_package(nlohmann_json 3 CONFIG REQUIRED)
dustdome_add_library(sequence src/exposure.cpp src/look.cpp src/frames.cpp src/frame_renderer.cpp
  src/sequence.cpp src/frame_bench.cpp src/movie.cpp)
target_link_libraries(dustdome_sequence
  PUBLIC dustdome_timeline dustdome_render dustdome_sky dustdome_fisheye dustdome_color dustdome_image
         dustdome_scene dustdome_base
  PRIVATE dustdome_accuracy OpenEXR::OpenEXR nlohmann_json::nlohmann_json dustdome_gl dustdome_warnings dustdome_opt)

if(DUSTDOME_BUILD_TESTS)
  dustdome_add_test(NAME sequence_tests SOURCES tests/frames_test.cpp tests/exposure_test.cpp tests/look_test.cpp
                    LIBS dustdome_sequence)
  dustdome_add_test(NAME sequence_gl_tests SOURCES tests/pipeline_test.cpp tests/refine_test.cpp tests/exposure_gl_test.cpp
                    LIBS dustdome_sequence
                    LABELS gl)
endif()

if(DUSTDOME_BUILD_TESTS)
  # dustdome render end to end: every show in shows/ at draft quality, oiiotool --info -v,
  # --resume, SIGINT.
  add_test(NAME Render.EveryShowRendersAtDraftAndValidates
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/tests/render_cli_test.sh $<TARGET_FILE:dustdome>
                   ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/render_cli_test)
  set_tests_properties(Render.EveryShowRendersAtDraftAndValidates PROPERTIES
                       LABELS "integration;gl" TIMEOUT 900)
endif()
