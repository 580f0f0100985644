# The viewer's logic (viewer/, no window): timeline, orbit camera, view scene, prediction session, UI
# scripts, the headless fallback.

file(GLOB MDMP_VIEWER_TEST_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_LIST_DIR}/test-*.cpp)
add_executable(mdmp_viewer_tests ${MDMP_VIEWER_TEST_FILES} ${PROJECT_SOURCE_DIR}/tests/support/demo-clip.cpp)
target_link_libraries(mdmp_viewer_tests PRIVATE opencv_imgcodecs opencv_videoio mdmp_viewer_core GTest::gtest GTest::gtest_main)
target_compile_definitions(mdmp_viewer_tests PRIVATE
  MDMP_FIXTURES_DIR="${PROJECT_SOURCE_DIR}/tests/fixtures")
gtest_discover_tests(mdmp_viewer_tests DISCOVERY_TIMEOUT 60 PROPERTIES ENVIRONMENT "LP_NUM_THREADS=1")

# mdmp view in a window under Xvfb (skipped, exit 77, without Xvfb).
if(TARGET mdmp_viewer)
  add_test(NAME ViewerWindow COMMAND bash ${CMAKE_CURRENT_LIST_DIR}/test-view-window.sh $<TARGET_FILE:mdmp> ${PROJECT_SOURCE_DIR}/tests/fixtures)
  set_tests_properties(ViewerWindow PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600 ENVIRONMENT "LP_NUM_THREADS=1")
endif()
# Mouse and keyboard through xdotool (skipped, exit 77, without Xvfb or xdotool).
if(TARGET mdmp_viewer)
  add_test(NAME ViewerInput COMMAND bash ${CMAKE_CURRENT_LIST_DIR}/test-view-input.sh $<TARGET_FILE:mdmp> ${PROJECT_SOURCE_DIR}/tests/fixtures)
  set_tests_properties(ViewerInput PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600 ENVIRONMENT "LP_NUM_THREADS=1")
endif()
