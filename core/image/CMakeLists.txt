# dustdome_image: EXR reading and writing (atomic, multithreaded, attributes).
find_package(PNG REQUIRED)
find_package(TIFF REQUIRED)
add_library(dustdome_image src/exr.cpp src/cube_map.cpp src/png.cpp src/tiff.cpp)
add_library(dustdome::image ALIAS dustdome_image)
target_include_directories(dustdome_image PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(dustdome_image PUBLIC dustdome_base glm::glm
                      PRIVATE OpenEXR::OpenEXR PNG::PNG TIFF::TIFF dustdome_warnings dustdome_opt)
set_target_properties(dustdome_image PROPERTIES EXPORT_NAME image)
install(TARGETS dustdome_image EXPORT dustdomeTargets)
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

if(DUSTDOME_BUILD_TESTS)
  dustdome_add_test(NAME image_tests SOURCES tests/exr_test.cpp tests/png_tiff_test.cpp LIBS dustdome_image)
endif()
