# dustdome_base: errors, checks, atomic files and locks, contained tasks, stable hashing,
# suggestions, progress, version.
find_package(Git QUIET)
set(DUSTDOME_GIT_SUFFIX "")
if(GIT_FOUND AND EXISTS ${PROJECT_SOURCE_DIR}/.git)
  execute_process(COMMAND ${GIT_EXECUTABLE} rev-parse --short HEAD
                  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} OUTPUT_VARIABLE commit
                  OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET RESULT_VARIABLE rc)
  if(rc EQUAL 0 AND commit)
    set(DUSTDOME_GIT_SUFFIX "+${commit}")
  endif()
endif()
configure_file(src/version.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/version.cpp @ONLY)

dustdome_add_library(base
  src/atomic_file.cpp src/contained.cpp src/error.cpp src/format.cpp src/generation.cpp src/hash.cpp
  src/progress.cpp src/suggest.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/version.cpp)
target_link_libraries(dustdome_base PRIVATE dustdome_warnings dustdome_opt PUBLIC Threads::Threads)

if(DUSTDOME_BUILD_TESTS)
  dustdome_add_test(NAME base_tests SOURCES tests/base_test.cpp LIBS dustdome_base)
endif()
