# dustdome_add_library(<name> <sources>...): the library dustdome_<name>, with the alias and
# export name dustdome::<name>, its include/ folder public, installed with its headers in the
# dustdome CMake package. One folder, one library (STYLE.md).
function(dustdome_add_library name)
  add_library(dustdome_${name} ${ARGN})
  add_library(dustdome::${name} ALIAS dustdome_${name})
  target_include_directories(dustdome_${name} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
  set_target_properties(dustdome_${name} PROPERTIES EXPORT_NAME ${name})
  install(TARGETS dustdome_${name} EXPORT dustdomeTargets)
  install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
endfunction()
