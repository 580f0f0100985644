# Renderer tests: real frames on headless EGL (llvmpipe in CI), golden images, video round trips.
add_executable(mdmp_render_tests test-render.cpp test-renderer-target.cpp ../support/demo-clip.cpp)
target_link_libraries(mdmp_render_tests PRIVATE mdmp_render GTest::gtest GTest::gtest_main)
target_compile_definitions(mdmp_render_tests PRIVATE
  MDMP_GOLDEN_DIR="${CMAKE_CURRENT_SOURCE_DIR}/golden"
  MDMP_RENDER_TEST_OUT="${CMAKE_CURRENT_BINARY_DIR}/out"
  MDMP_BINARY="$<TARGET_FILE:mdmp>")
add_dependencies(mdmp_render_tests mdmp)
# One llvmpipe thread per test process, so ctest -j2 does not oversubscribe two cores.
gtest_discover_tests(mdmp_render_tests
  PROPERTIES ENVIRONMENT "LP_NUM_THREADS=1" LABELS "render"
  DISCOVERY_TIMEOUT 60)

# Text overlays drawn in GL against the CPU compositor (render/text-layer.h, render/text.h).
add_executable(mdmp_text_tests test-text.cpp)
target_link_libraries(mdmp_text_tests PRIVATE mdmp_render GTest::gtest GTest::gtest_main)
gtest_discover_tests(mdmp_text_tests
  PROPERTIES ENVIRONMENT "LP_NUM_THREADS=1" LABELS "render"
  DISCOVERY_TIMEOUT 60)
