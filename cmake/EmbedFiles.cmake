# Files the binary carries (shaders, the OCIO config, the default show) stay source files in the
# tree (STYLE.md: never shader source in C++ string literals): they are embedded at build time as
# byte arrays.
#
# dustdome_embed_files(<target> NAMESPACE <ns> ROOT <dir> FILES <f>...)
#   adds a generated source to <target> defining
#     std::span<const dustdome::EmbeddedFile> dustdome::<ns>::embeddedFiles();
#   Each entry has the file's name relative to ROOT (what #include and lookups use) and its path
#   relative to the project root (what error messages print).
set(_DUSTDOME_EMBED_SCRIPT ${CMAKE_CURRENT_LIST_DIR}/EmbedFilesScript.cmake)

function(dustdome_embed_files target)
  cmake_parse_arguments(E "" "NAMESPACE;ROOT" "FILES" ${ARGN})
  set(out ${CMAKE_CURRENT_BINARY_DIR}/${E_NAMESPACE}_embedded_files.cpp)
  set(abs_files)
  foreach(f ${E_FILES})
    get_filename_component(a ${f} ABSOLUTE BASE_DIR ${CMAKE_CURRENT_SOURCE_DIR})
    list(APPEND abs_files ${a})
  endforeach()
  get_filename_component(root ${E_ROOT} ABSOLUTE BASE_DIR ${CMAKE_CURRENT_SOURCE_DIR})
  string(REPLACE ";" "|" files_arg "${abs_files}")
  add_custom_command(
    OUTPUT ${out}
    COMMAND ${CMAKE_COMMAND} -DOUT=${out} -DNAMESPACE=${E_NAMESPACE} -DROOT=${root}
            -DPROJECT_ROOT=${PROJECT_SOURCE_DIR} "-DFILES=${files_arg}"
            -P ${_DUSTDOME_EMBED_SCRIPT}
    DEPENDS ${abs_files} ${_DUSTDOME_EMBED_SCRIPT}
    COMMENT "Embedding files for ${E_NAMESPACE}"
    VERBATIM)
  target_sources(${target} PRIVATE ${out})
  # The generated file includes dustdome/base/embedded_file.h.
  target_link_libraries(${target} PRIVATE dustdome_base)
endfunction()
