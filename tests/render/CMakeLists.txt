# Renderer tests: real frames on headless EGL (llvmpipe in CI), golden images, video round trips. One file
# per module of render/ (test-<module>.cpp); `mdmp render` end to end is tests/app/test-render-command.cpp.
add_executable(mdmp_render_tests
  test-body-pass.cpp
  test-body-scene.cpp
  test-build-scene.cpp
  test-egl-context.cpp
  test-frame-loop.cpp
  test-frame-writer.cpp
  test-mp4-muxer.cpp
  test-png-encoder.cpp
  test-plot.cpp
  test-render-job.cpp
  test-renderer.cpp
  test-renderer-layer.cpp
  test-renderer-target.cpp
  test-text.cpp
  test-yuv-convert.cpp
  ../app/test-render-command.cpp
  ../support/demo-clip.cpp)
target_link_libraries(mdmp_render_tests PRIVATE opencv_imgcodecs opencv_videoio mdmp_render GTest::gtest GTest::gtest_main nlohmann_json::nlohmann_json)
target_compile_definitions(mdmp_render_tests PRIVATE
  MDMP_GOLDEN_DIR="${CMAKE_CURRENT_SOURCE_DIR}/golden"
  MDMP_RENDER_TEST_OUT="${CMAKE_CURRENT_BINARY_DIR}/out"
  MDMP_BINARY="$<TARGET_FILE:mdmp>")
add_dependencies(mdmp_render_tests mdmp)
# One llvmpipe thread per test process, so ctest -j2 does not oversubscribe two cores.
gtest_discover_tests(mdmp_render_tests
  PROPERTIES ENVIRONMENT "LP_NUM_THREADS=1" LABELS "render"
  DISCOVERY_TIMEOUT 60)
