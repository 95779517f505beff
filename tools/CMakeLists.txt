# tools/: the dustdome command. Thin: it parses arguments and calls library code.
add_executable(dustdome
  main.cpp
  cmd_info.cpp
  cmd_render.cpp
  cmd_fisheye.cpp
  cmd_optics.cpp
  cmd_timeline.cpp
  cmd_volumes.cpp
  cmd_sequence.cpp
  cmd_accuracy.cpp
  cmd_farm.cpp
  cmd_preview.cpp
  cmd_reconstruct.cpp
  cmd_sky.cpp
)
target_link_libraries(dustdome PRIVATE dustdome_core dustdome_render dustdome_color dustdome_fisheye dustdome_optics TBB::tbb dustdome_timeline dustdome_volumes CLI11::CLI11 dustdome_warnings dustdome_opt)
# The README's main job renders the default show from the binary itself.
dustdome_embed_files(dustdome NAMESPACE embedded_shows ROOT ${PROJECT_SOURCE_DIR}/shows
  FILES ${PROJECT_SOURCE_DIR}/shows/default.yaml)
# Each area's library (one line each).
target_link_libraries(dustdome PRIVATE dustdome_sequence)
target_link_libraries(dustdome PRIVATE dustdome_accuracy)
target_link_libraries(dustdome PRIVATE dustdome_farm)
target_link_libraries(dustdome PRIVATE dustdome_preview)
target_link_libraries(dustdome PRIVATE dustdome_reconstruct)
target_link_libraries(dustdome PRIVATE dustdome_sky)
install(TARGETS dustdome EXPORT dustdomeTargets)
