# dustdome_fuzz: the seeded mutation fuzzer of the parsers and volume readers (issue 18;
# fuzz_main.cpp says how it works). The main suite runs each target for a few seconds in the
# release build; scripts/sanitize runs them longer under AddressSanitizer and UBSan.
add_executable(dustdome_fuzz fuzz_main.cpp fuzz_targets.cpp)
target_link_libraries(dustdome_fuzz PRIVATE dustdome_timeline dustdome_volumes dustdome_reconstruct
                      dustdome_optics dustdome_scene dustdome_base dustdome_warnings dustdome_opt)

# Seeds: every show and bad show file of the tree, the volume fixtures; the targets add valid
# files of their own format. Seconds per target in the main suite: a smoke test of every target
# (the sanitizer run is the long one).
set(_shows ${PROJECT_SOURCE_DIR}/shows ${PROJECT_SOURCE_DIR}/timeline/tests/data/bad
           ${PROJECT_SOURCE_DIR}/farm/tests/data ${PROJECT_SOURCE_DIR}/preview/tests/data)
set(_bad_volumes ${PROJECT_SOURCE_DIR}/core/volumes/tests/data/bad)
foreach(target show sidecar vdb-header vdb fits table)
  set(seeds)
  if(target STREQUAL "show")
    set(seeds ${_shows})
  elseif(target MATCHES "^vdb")
    set(seeds ${_bad_volumes}/heap_corruption.vdb ${_bad_volumes}/memory_bomb.vdb)
  endif()
  add_test(NAME Fuzz.${target}
           COMMAND dustdome_fuzz --target ${target} --seconds 8 --seed 18
                   --out ${CMAKE_CURRENT_BINARY_DIR}/failures ${seeds})
  set_tests_properties(Fuzz.${target} PROPERTIES LABELS "fuzz" TIMEOUT 300)
endforeach()
