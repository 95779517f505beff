# core/: physics, volumes, the ray-caster, color and image I/O, the headless GL context.
# Each part is its own library target in its own folder; dustdome::core links them all.
add_subdirectory(base)
add_subdirectory(scene)
add_subdirectory(gl)
add_subdirectory(image)
add_subdirectory(volumes)
add_subdirectory(optics)
add_subdirectory(color)
add_subdirectory(render)
add_subdirectory(sky)

add_library(dustdome_core INTERFACE)
add_library(dustdome::core ALIAS dustdome_core)
target_link_libraries(dustdome_core INTERFACE dustdome_base dustdome_scene dustdome_gl dustdome_image dustdome_color dustdome_optics dustdome_volumes dustdome_render dustdome_sky)
set_target_properties(dustdome_core PROPERTIES EXPORT_NAME core)
install(TARGETS dustdome_core EXPORT dustdomeTargets)
