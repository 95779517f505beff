# dustdome_scene: the evaluated scene state at a frame (plain structs), its JSON form and the
# frame-file naming. Filled by timeline/, consumed by the renderer; no show-file parsing here.
add_library(dustdome_scene src/scene.cpp src/scene_json.cpp)
add_library(dustdome::scene ALIAS dustdome_scene)
target_include_directories(dustdome_scene PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(dustdome_scene PUBLIC dustdome_base glm::glm
                      PRIVATE dustdome_warnings dustdome_opt)
set_target_properties(dustdome_scene PROPERTIES EXPORT_NAME scene)
install(TARGETS dustdome_scene EXPORT dustdomeTargets)
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

if(DUSTDOME_BUILD_TESTS)
  dustdome_add_test(NAME scene_tests SOURCES tests/scene_test.cpp LIBS dustdome_scene)
endif()
