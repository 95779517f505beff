# dustdome_scene: the evaluated scene state at a frame (plain structs), its JSON form and the
# frame-file naming. Filled by timeline/, consumed by the renderer; no show-file parsing here.
dustdome_add_library(scene src/generator_recipe.cpp src/scene.cpp src/scene_json.cpp)
target_link_libraries(dustdome_scene PUBLIC dustdome_base glm::glm
                      PRIVATE dustdome_warnings dustdome_opt)

if(DUSTDOME_BUILD_TESTS)
  dustdome_add_test(NAME scene_tests SOURCES tests/scene_test.cpp LIBS dustdome_scene)
endif()
