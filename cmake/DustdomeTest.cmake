# dustdome_add_test(NAME name SOURCES ... LIBS ...): one GoogleTest binary per library folder
# (STYLE.md), each test case registered with CTest. Tests run from the source tree root so that
# fixture paths such as tests/data/... resolve.
# Helpers shared by the test binaries (tests/support/include/dustdome/testing/).
add_library(dustdome_test_support INTERFACE)
target_include_directories(dustdome_test_support INTERFACE ${PROJECT_SOURCE_DIR}/tests/support/include)

function(dustdome_add_test)
  cmake_parse_arguments(T "" "NAME" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${T_NAME} ${T_SOURCES})
  target_link_libraries(${T_NAME} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main
                        dustdome_test_support dustdome_warnings dustdome_opt)
  target_compile_definitions(${T_NAME} PRIVATE
    DUSTDOME_SOURCE_DIR="${PROJECT_SOURCE_DIR}" DUSTDOME_BINARY_DIR="${PROJECT_BINARY_DIR}")
  set(labels ${T_LABELS})
  if(NOT labels)
    set(labels unit)
  endif()
  gtest_discover_tests(${T_NAME} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                       PROPERTIES LABELS "${labels}" DISCOVERY_TIMEOUT 60)
endfunction()
