# dustdome_accuracy: the exact Monte-Carlo reference (a volumetric path tracer), the fast
# renderer's error measured against it, and the accuracy report (issue 10).
dustdome_add_library(accuracy src/path_tracer.cpp src/slab.cpp src/sphere.cpp src/image_error.cpp src/measure.cpp src/gate.cpp
                      src/report.cpp src/gl_path_tracer.cpp)
dustdome_embed_files(dustdome_accuracy NAMESPACE accuracy_shaders ROOT shaders
  FILES shaders/accuracy/path_trace.comp)
find_package(nlohmann_json 3 CONFIG REQUIRED)
target_link_libraries(dustdome_accuracy
  PUBLIC dustdome_base dustdome_image dustdome_optics dustdome_volumes dustdome_render dustdome_color dustdome_scene glm::glm
  PRIVATE TBB::tbb nlohmann_json::nlohmann_json dustdome_gl dustdome_warnings dustdome_opt)

if(DUSTDOME_BUILD_TESTS)
  dustdome_add_test(NAME accuracy_tests SOURCES tests/reference_test.cpp tests/lit_volume_test.cpp tests/sphere_test.cpp
                    LIBS dustdome_accuracy dustdome_fisheye TBB::tbb)
endif()

if(DUSTDOME_BUILD_TESTS)
  # The gate's bound, its baseline file, and perturbed renderers that it must catch: 411 s on the
  # shared machine at a load of 9 (18 scenes, the object-space solutions of 12 dusts × 3 presets,
  # again for the faults that change the optics; before them about 1 min).
  dustdome_add_test(NAME accuracy_gate_tests SOURCES tests/gate_test.cpp LIBS dustdome_accuracy)
endif()

if(DUSTDOME_BUILD_TESTS)
  # The extremes suite (issue 10 item 4): one binary per area, small grids, < 60 s each.
  dustdome_add_test(NAME accuracy_extremes_optics_tests SOURCES tests/extremes_optics.cpp
                    LIBS dustdome_accuracy)
  dustdome_add_test(NAME accuracy_extremes_volumes_tests SOURCES tests/extremes_volumes.cpp
                    LIBS dustdome_accuracy)
  dustdome_add_test(NAME accuracy_extremes_render_tests SOURCES tests/extremes_render.cpp
                    LIBS dustdome_accuracy)
endif()

if(DUSTDOME_BUILD_TESTS)
  dustdome_add_test(NAME accuracy_extremes_gpu_tests SOURCES tests/extremes_gpu.cpp
                    LIBS dustdome_accuracy dustdome_gl LABELS gl)
endif()

if(DUSTDOME_BUILD_TESTS)
  dustdome_add_test(NAME accuracy_extremes_fisheye_tests SOURCES tests/extremes_fisheye.cpp
                    LIBS dustdome_fisheye)
endif()

if(DUSTDOME_BUILD_TESTS)
  dustdome_add_test(NAME accuracy_extremes_timeline_tests SOURCES tests/extremes_timeline.cpp
                    LIBS dustdome_timeline)
endif()

if(DUSTDOME_BUILD_TESTS)
  # The accuracy gate (issue 17 item 6, docs/accuracy.md "The gate"): the report at its quick sizes
  # compared with the committed baseline; fails when an error grows beyond the reference's noise or
  # when one of the deliberate renderer faults would pass. 18 scenes × 10 configurations, the
  # object-space solutions and the faults: 420 s of CPU (917 s wall on the shared machine at a load
  # of 8-13; before the spheres, the object rows and the reference's equiangular sampling, 158 s of
  # CPU and 290 s wall at a load of 7), so about 3.5 min of 2 quiet cores.
  add_test(NAME accuracy_gate
           COMMAND dustdome accuracy report --quick --check accuracy/baseline/quick.json
                   --out ${PROJECT_BINARY_DIR}/accuracy-quick/accuracy.md
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(accuracy_gate PROPERTIES LABELS integration TIMEOUT 900)
endif()

if(DUSTDOME_BUILD_TESTS)
  # Issue 21: the uniform sphere's escaping light on the GPU against the exact values (~10 s a case).
  dustdome_add_test(NAME accuracy_sphere_tests SOURCES tests/sphere_render_test.cpp
                    LIBS dustdome_accuracy dustdome_gl LABELS gl)
endif()

if(DUSTDOME_BUILD_TESTS)
  # Issue 21 item 8: the reference's GL port against the CPU reference (~10 s).
  dustdome_add_test(NAME accuracy_gl_reference_tests SOURCES tests/gl_path_tracer_test.cpp
                    LIBS dustdome_accuracy dustdome_gl LABELS gl)
endif()
