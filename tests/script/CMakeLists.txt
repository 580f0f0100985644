# Scripted renders (script/): the format's reader, the timeline, cameras without GL; whole renders on
# headless EGL with golden frames; the command (batches, shards, SIGKILL and --resume) in
# test-render-script.sh; the JSON Schema against the examples in test-schema.py.
add_executable(mdmp_script_tests
  test-script-json.cpp
  test-frame-cues.cpp
  test-camera-track.cpp
  test-script-render.cpp
  ../support/demo-clip.cpp)
target_link_libraries(mdmp_script_tests PRIVATE opencv_imgcodecs opencv_videoio mdmp_script GTest::gtest GTest::gtest_main nlohmann_json::nlohmann_json)
target_compile_definitions(mdmp_script_tests PRIVATE
  MDMP_GOLDEN_DIR="${CMAKE_CURRENT_SOURCE_DIR}/golden"
  MDMP_RENDER_TEST_OUT="${CMAKE_CURRENT_BINARY_DIR}/out"
  MDMP_BINARY="$<TARGET_FILE:mdmp>"
  MDMP_FIXTURES_DIR="${PROJECT_SOURCE_DIR}/tests/fixtures"
  MDMP_FUZZ_REGRESSIONS_DIR="${PROJECT_SOURCE_DIR}/tests/fuzz/regressions"
  MDMP_ASSETS_DIR="${PROJECT_SOURCE_DIR}/assets")
gtest_discover_tests(mdmp_script_tests
  PROPERTIES ENVIRONMENT "LP_NUM_THREADS=1" LABELS "render"
  DISCOVERY_TIMEOUT 60)

add_test(NAME script_command COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test-render-script.sh $<TARGET_FILE:mdmp> ${PROJECT_SOURCE_DIR})
set_tests_properties(script_command PROPERTIES TIMEOUT 900 SKIP_RETURN_CODE 77 ENVIRONMENT "LP_NUM_THREADS=1")
add_test(NAME script_schema COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test-schema.py ${PROJECT_SOURCE_DIR} $<TARGET_FILE:mdmp>)
set_tests_properties(script_schema PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120)
# A batch of 200 results files with 5 % damaged: every good item rendered, each bad one reported, exit 3.
add_test(NAME script_corrupt_batch COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test-corrupt-batch.sh $<TARGET_FILE:mdmp>)
set_tests_properties(script_corrupt_batch PROPERTIES TIMEOUT 600 SKIP_RETURN_CODE 77 ENVIRONMENT "LP_NUM_THREADS=1")
