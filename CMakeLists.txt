cmake_minimum_required(VERSION 3.25)
project(dustdome VERSION 0.1.0
        DESCRIPTION "Physically based nebula rendering for planetarium domes"
        LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(DUSTDOME_WERROR "Treat compiler warnings as errors" OFF)
option(DUSTDOME_BUILD_TESTS "Build the test suite" ON)

include(GNUInstallDirs)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

# Shared compiler settings live in INTERFACE targets (STYLE.md), linked by every target.
add_library(dustdome_warnings INTERFACE)
target_compile_options(dustdome_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wold-style-cast -Wcast-align
  -Wunused -Woverloaded-virtual -Wdouble-promotion -Wformat=2
  -Wno-missing-field-initializers  # C++20 designated initializers leave the rest defaulted
  -Wno-restrict  # GCC 12 false positives in std::string operations (GCC PRs 105329, 105651)
  $<$<BOOL:${DUSTDOME_WERROR}>:-Werror>)
add_library(dustdome_opt INTERFACE)
# Math functions never set errno here, which lets the compiler inline and vectorize sqrt.
target_compile_options(dustdome_opt INTERFACE -fno-math-errno)
install(TARGETS dustdome_warnings dustdome_opt EXPORT dustdomeTargets)

# Every dependency is a Debian 12 package installed by scripts/setup.
find_package(PkgConfig REQUIRED)
pkg_check_modules(EPOXY REQUIRED IMPORTED_TARGET epoxy)
find_package(Threads REQUIRED)
find_package(OpenEXR 3 CONFIG REQUIRED)
# Debian's OpenColorIOConfig.cmake sits in /usr/share/cmake and computes a wrong prefix from
# there ("/include"); its pkg-config file is right.
pkg_check_modules(OCIO REQUIRED IMPORTED_TARGET OpenColorIO>=2.1)
find_package(CLI11 CONFIG REQUIRED)
find_package(glm CONFIG REQUIRED)
find_package(TBB CONFIG REQUIRED)

include(cmake/EmbedFiles.cmake)
include(cmake/DustdomeLibrary.cmake)

if(DUSTDOME_BUILD_TESTS)
  enable_testing()
  find_package(GTest CONFIG REQUIRED)
  include(GoogleTest)
  include(cmake/DustdomeTest.cmake)
endif()

add_subdirectory(core)
add_subdirectory(timeline)
add_subdirectory(fisheye)
add_subdirectory(sequence)
add_subdirectory(accuracy)
add_subdirectory(farm)
add_subdirectory(preview)
add_subdirectory(reconstruct)
add_subdirectory(tools)
if(DUSTDOME_BUILD_TESTS)
  add_subdirectory(tests)
endif()

# The CMake package: find_package(dustdome) gives dustdome::core, dustdome::timeline, ...
include(CMakePackageConfigHelpers)
install(EXPORT dustdomeTargets NAMESPACE dustdome::
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/dustdome)
configure_package_config_file(cmake/dustdomeConfig.cmake.in
  ${PROJECT_BINARY_DIR}/dustdomeConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/dustdome)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/dustdomeConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/dustdomeConfig.cmake
              ${PROJECT_BINARY_DIR}/dustdomeConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/dustdome)
