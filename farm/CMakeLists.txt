# dustdome_farm: rendering a show on a cluster (issue [farm], docs/farm.md). Frame sets and
# chunks, Slurm job-array scripts and submission, default resource requests from the show.
# The scheduler does the scheduling; frames on disk are the truth about what is done.
dustdome_add_library(farm src/bench.cpp src/farm.cpp src/frame_set.cpp src/resources.cpp src/slurm.cpp)
target_link_libraries(dustdome_farm PUBLIC dustdome_sequence dustdome_timeline dustdome_scene dustdome_base
                      PRIVATE dustdome_fisheye dustdome_volumes dustdome_warnings dustdome_opt)

if(DUSTDOME_BUILD_TESTS)
  dustdome_add_test(NAME farm_tests SOURCES tests/frame_set_test.cpp tests/slurm_script_test.cpp
                    tests/plan_test.cpp LIBS dustdome_farm)
  # End to end with the dustdome command; both share one table cache, so the scattering table
  # of the tiny show is computed once (and concurrently created entries are exercised for real).
  set(farm_cache ${CMAKE_CURRENT_BINARY_DIR}/test-cache)
  add_test(NAME Farm.ChunkedRendersAreIdenticalAndStatusFindsLostFrames
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/tests/determinism_test.sh $<TARGET_FILE:dustdome>
                   ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/determinism_test ${farm_cache})
  set_tests_properties(Farm.ChunkedRendersAreIdenticalAndStatusFindsLostFrames
                       PROPERTIES LABELS "integration;gl" TIMEOUT 300)
  # Processes racing on one new cache entry: computed once, loaded by the others.
  add_test(NAME Farm.ConcurrentTasksComputeASharedTableOnce
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/tests/cache_race_test.sh $<TARGET_FILE:dustdome>
                   ${CMAKE_CURRENT_BINARY_DIR}/cache_race_test)
  set_tests_properties(Farm.ConcurrentTasksComputeASharedTableOnce
                       PROPERTIES LABELS integration TIMEOUT 120)
  # A real single-node Slurm on loopback (munge, slurmctld, slurmd from scripts/debian-packages.txt).
  add_test(NAME Farm.SlurmJobArrayRendersTheShow
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/tests/slurm_test.sh $<TARGET_FILE:dustdome>
                   ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/slurm_test ${farm_cache})
  set_tests_properties(Farm.SlurmJobArrayRendersTheShow
                       PROPERTIES LABELS "integration;gl;slurm" TIMEOUT 300)
endif()
