# tools/: the dustdome command. Thin: it parses arguments and calls library code.
add_executable(dustdome
  main.cpp
  cmd_info.cpp
)
target_link_libraries(dustdome PRIVATE dustdome_core CLI11::CLI11 dustdome_warnings dustdome_opt)
install(TARGETS dustdome EXPORT dustdomeTargets)
