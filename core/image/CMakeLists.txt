# dustdome_image: EXR reading and writing (atomic, multithreaded, attributes); PNG, TIFF and
# JPEG review frames (8-bit dithered, 16-bit).
find_package(PNG REQUIRED)
find_package(TIFF REQUIRED)
find_package(JPEG REQUIRED)
dustdome_add_library(image src/exr.cpp src/cube_map.cpp src/png.cpp src/tiff.cpp src/jpeg.cpp src/display.cpp)
target_link_libraries(dustdome_image PUBLIC dustdome_base glm::glm
                      PRIVATE OpenEXR::OpenEXR PNG::PNG TIFF::TIFF JPEG::JPEG dustdome_warnings dustdome_opt)

if(DUSTDOME_BUILD_TESTS)
  dustdome_add_test(NAME image_tests SOURCES tests/exr_test.cpp tests/png_tiff_test.cpp LIBS dustdome_image)
endif()
