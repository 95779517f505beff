# Integration tests across libraries and the dustdome command.

# cmake --install gives a dustdome on the PATH and a CMake package another program can link.
add_test(NAME Install.ConsumerLinksTheInstalledPackage
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/install_test.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(Install.ConsumerLinksTheInstalledPackage PROPERTIES LABELS integration TIMEOUT 600)

# dustdome still: perspective, cube and dome views of a show, read back by exrheader.
add_test(NAME Still.RendersEveryViewOfTheDefaultShow
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/still_test.sh $<TARGET_FILE:dustdome> ${PROJECT_SOURCE_DIR}
                 ${CMAKE_CURRENT_BINARY_DIR}/still_test)
set_tests_properties(Still.RendersEveryViewOfTheDefaultShow PROPERTIES LABELS "integration;gl" TIMEOUT 900)

# dustdome look --reddening: the demo's reddened dust measured and mapped (docs/look.md).
add_test(NAME Look.MeasuresTheDemosReddenedDust
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/look_cli_test.sh $<TARGET_FILE:dustdome> ${PROJECT_SOURCE_DIR}
                 ${CMAKE_CURRENT_BINARY_DIR}/look_cli_test)
set_tests_properties(Look.MeasuresTheDemosReddenedDust PROPERTIES LABELS "integration;gl" TIMEOUT 300)

# dustdome bench render --quick: the paper's table, with the two reference kernels, each row
# with a positive frame rate.
add_test(NAME Bench.RenderQuickPrintsThePapersTableAndBothReferenceKernels
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/bench_render_test.sh $<TARGET_FILE:dustdome>)
set_tests_properties(Bench.RenderQuickPrintsThePapersTableAndBothReferenceKernels PROPERTIES LABELS "integration;gl" TIMEOUT 300)

# dustdome bench bake: the lit volume's bake alone, a row per star count with and without the
# object-space multiple scattering; bench render's lit rows with the bake's own time.
add_test(NAME Bench.BakePrintsEveryStarCountWithAndWithoutMultipleScattering
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/bench_bake_test.sh $<TARGET_FILE:dustdome>)
set_tests_properties(Bench.BakePrintsEveryStarCountWithAndWithoutMultipleScattering PROPERTIES LABELS "integration;gl" TIMEOUT 300)

# dustdome render against clumsy and hostile use (issue 18): the whole render's memory budget,
# two renders of one folder kept apart, what a SIGKILL leaves cleaned up, no writes outside the
# output folder.
add_test(NAME Hostile.RenderRefusesCleansUpAndStaysInItsFolder
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/hostile_render_test.sh $<TARGET_FILE:dustdome> ${PROJECT_SOURCE_DIR}
                 ${CMAKE_CURRENT_BINARY_DIR}/hostile_render_test)
set_tests_properties(Hostile.RenderRefusesCleansUpAndStaysInItsFolder PROPERTIES LABELS "integration;gl" TIMEOUT 300)

# The fuzz driver and a short run of every target (tests/fuzz/CMakeLists.txt).
add_subdirectory(fuzz)

# Issue 20: a star bright enough to exceed the half range gives finite half EXRs, clamped and
# counted (docs/color.md).
add_test(NAME Render.HalfFramesHoldNoInfinityFromABrightStar
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/half_range_test.sh $<TARGET_FILE:dustdome> ${PROJECT_SOURCE_DIR}
                 ${CMAKE_CURRENT_BINARY_DIR}/half_range_test)
set_tests_properties(Render.HalfFramesHoldNoInfinityFromABrightStar PROPERTIES LABELS "integration;gl" TIMEOUT 300)

# Issue 20 item 6: every delivery format and the IMERSA naming, read back by oiiotool.
add_test(NAME Render.DeliversEveryFormatReadBackByOiiotool
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/delivery_test.sh $<TARGET_FILE:dustdome> ${PROJECT_SOURCE_DIR}
                 ${CMAKE_CURRENT_BINARY_DIR}/delivery_test)
set_tests_properties(Render.DeliversEveryFormatReadBackByOiiotool PROPERTIES LABELS "integration;gl" TIMEOUT 300)

# Issue 20 item 8: render --guides on the review outputs only; still --view dome-sim.
add_test(NAME Render.GuidesOnReviewOutputsOnly
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/guides_test.sh $<TARGET_FILE:dustdome> ${PROJECT_SOURCE_DIR}
                 ${CMAKE_CURRENT_BINARY_DIR}/guides_test)
set_tests_properties(Render.GuidesOnReviewOutputsOnly PROPERTIES LABELS "integration;gl" TIMEOUT 300)

# Issue 20 item 7: a review movie (ffmpeg) read back by ffprobe, and a labelled contact sheet.
add_test(NAME Render.MovieAndContactSheetForReview
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/movie_test.sh $<TARGET_FILE:dustdome> ${PROJECT_SOURCE_DIR}
                 ${CMAKE_CURRENT_BINARY_DIR}/movie_test)
set_tests_properties(Render.MovieAndContactSheetForReview PROPERTIES LABELS "integration;gl" TIMEOUT 300)

# Issue 20: an edit late in a 600-frame show re-renders only the frames whose evaluated state
# it changed, and --resume and farm status say which and why.
add_test(NAME Render.AnEditReRendersOnlyTheFramesItChanges
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/invalidation_test.sh $<TARGET_FILE:dustdome> ${PROJECT_SOURCE_DIR}
                 ${CMAKE_CURRENT_BINARY_DIR}/invalidation_test)
set_tests_properties(Render.AnEditReRendersOnlyTheFramesItChanges PROPERTIES LABELS "integration;gl" TIMEOUT 300)

# dustdome generate: the show schema's ranges for its options (issue 20).
add_test(NAME Generate.TakesWhatAShowsGeneratorTakes
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/generate_cli_test.sh $<TARGET_FILE:dustdome>
                 ${CMAKE_CURRENT_BINARY_DIR}/generate_cli_test)
set_tests_properties(Generate.TakesWhatAShowsGeneratorTakes PROPERTIES LABELS integration TIMEOUT 120)

# validate fails iff render would (issue 20): every bad fixture and the colour names.
add_test(NAME Validate.FailsIfAndOnlyIfRenderWould
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/validate_render_test.sh $<TARGET_FILE:dustdome> ${PROJECT_SOURCE_DIR}
                 ${CMAKE_CURRENT_BINARY_DIR}/validate_render_test)
set_tests_properties(Validate.FailsIfAndOnlyIfRenderWould PROPERTIES LABELS "integration;gl" TIMEOUT 600)

# One table of exit statuses for every command (README "Exit status"; issue 20).
add_test(NAME Cli.EveryCommandExitsWithTheDocumentedStatus
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/exit_status_test.sh $<TARGET_FILE:dustdome> ${PROJECT_SOURCE_DIR}
                 ${CMAKE_CURRENT_BINARY_DIR}/exit_status_test)
set_tests_properties(Cli.EveryCommandExitsWithTheDocumentedStatus PROPERTIES LABELS integration TIMEOUT 120)
