# Shaders are source files (STYLE.md): .comp/.glsl files in the tree are embedded into the binary
# at build time as byte arrays, never as hand-written C++ string literals.
#
# dustdome_embed_shaders(<target> NAMESPACE <ns> ROOT <dir> FILES <f>...)
#   adds a generated source to <target> defining
#     std::span<const dustdome::gl::EmbeddedShader> dustdome::<ns>::embeddedShaders();
#   Each entry has the file's name relative to ROOT (what #include uses) and its path relative to
#   the project root (what error messages print).
set(_DUSTDOME_EMBED_SCRIPT ${CMAKE_CURRENT_LIST_DIR}/EmbedShadersScript.cmake)

function(dustdome_embed_shaders target)
  cmake_parse_arguments(E "" "NAMESPACE;ROOT" "FILES" ${ARGN})
  set(out ${CMAKE_CURRENT_BINARY_DIR}/${E_NAMESPACE}_embedded_shaders.cpp)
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
    COMMENT "Embedding shaders for ${E_NAMESPACE}"
    VERBATIM)
  target_sources(${target} PRIVATE ${out})
endfunction()
