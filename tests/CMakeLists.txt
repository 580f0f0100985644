find_package(GTest REQUIRED)
include(GoogleTest)

add_executable(mdmp_tests
  # One file per module, in the folders of the source tree (engine/<folder>/<module> -> engine/<folder>/test-<module>.cpp).
  engine/core/test-atomic-file.cpp
  engine/core/test-option-table.cpp
  engine/core/test-sha256.cpp
  engine/core/test-size-limits.cpp
  engine/core/test-thread-pool.cpp
  engine/formats/test-npy.cpp
  engine/formats/test-npz.cpp
  engine/formats/test-safetensors.cpp
  engine/network/test-attention.cpp
  engine/network/test-forward.cpp
  engine/network/test-gemm.cpp
  engine/network/test-gemm-backend.cpp
  engine/network/test-gemm-onednn.cpp
  engine/network/test-kernels.cpp
  engine/network/test-model.cpp
  engine/diffusion/test-box-muller.cpp
  engine/diffusion/test-fullsize.cpp
  engine/diffusion/test-noise.cpp
  engine/diffusion/test-sampler.cpp
  engine/diffusion/test-schedule.cpp
  engine/body/test-body-pose.cpp
  engine/body/test-bone-map.cpp
  engine/body/test-mesh-export.cpp
  engine/body/test-rig-loader.cpp
  engine/motion/test-bvh.cpp
  engine/motion/test-humanml.cpp
  engine/motion/test-humanml-features.cpp
  engine/motion/test-joint-rotations.cpp
  engine/prediction/test-engine-thread.cpp
  engine/prediction/test-metrics.cpp
  engine/prediction/test-pipeline.cpp
  engine/prediction/test-prediction.cpp
  engine/prediction/test-prefix-join.cpp
  engine/prediction/test-results.cpp
  engine/prediction/test-shipped-model.cpp
  engine/prediction/test-text-encoder.cpp
  engine/prediction/test-uncertainty.cpp
  app/test-cli.cpp
  app/test-eval-command.cpp
  app/test-progress.cpp
  engine/evaluation/test-calibration.cpp
  engine/evaluation/test-coverage.cpp
  engine/evaluation/test-dataset.cpp
  engine/evaluation/test-eval-items.cpp
  engine/evaluation/test-horizon-metrics.cpp
  engine/evaluation/test-item-metrics.cpp
  engine/evaluation/test-item-record.cpp
  engine/evaluation/test-npss.cpp
  engine/evaluation/test-report.cpp
  engine/evaluation/test-sparsification.cpp
  support/demo-clip.cpp
)
target_link_libraries(mdmp_tests PRIVATE mdmp_engine GTest::gtest GTest::gtest_main nlohmann_json::nlohmann_json)
target_compile_definitions(mdmp_tests PRIVATE
  MDMP_FIXTURES_DIR="${CMAKE_CURRENT_SOURCE_DIR}/fixtures"
  MDMP_FUZZ_REGRESSIONS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/fuzz/regressions"
  MDMP_ASSETS_DIR="${PROJECT_SOURCE_DIR}/assets"
  MDMP_FULLSIZE_DIR="${CMAKE_CURRENT_BINARY_DIR}/fullsize"
  MDMP_BINARY="$<TARGET_FILE:mdmp>"
  MDMP_VERSION="${PROJECT_VERSION}"
  MDMP_CMU22_DIR="${PROJECT_SOURCE_DIR}/../shared/data/cmu22")
add_dependencies(mdmp_tests mdmp)
# The glTF export is loaded back with assimp where the build has it.
find_package(assimp QUIET)
if(assimp_FOUND)
  target_link_libraries(mdmp_tests PRIVATE assimp::assimp)
  set_source_files_properties(engine/body/test-mesh-export.cpp PROPERTIES COMPILE_DEFINITIONS MDMP_HAVE_ASSIMP=1)
endif()
gtest_discover_tests(mdmp_tests
  TEST_FILTER "-FullSize*"
  DISCOVERY_TIMEOUT 60)
# The engine's parity tests once more with the network's GEMMs on oneDNN (fp32); the other backend
# must meet the same tolerances against the same references.
if(MDMP_HAVE_ONEDNN)
  gtest_discover_tests(mdmp_tests
    TEST_FILTER "Forward.*:Sampler.*:Prediction.*:ShippedModel.*:EngineThread.*:Pipeline.*"
    TEST_PREFIX "onednn."
    PROPERTIES ENVIRONMENT MDMP_TEST_GEMM=onednn
    DISCOVERY_TIMEOUT 60)
endif()

# Full-size parity: the reference (PyTorch) writes an upstream-style checkpoint, the converter turns it
# into our format, and the reference writes golden outputs for it; the C++ test then compares.
find_program(MDMP_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
set(FULLSIZE_DIR ${CMAKE_CURRENT_BINARY_DIR}/fullsize)
add_test(NAME fullsize_generate
  COMMAND ${CMAKE_COMMAND} -E env MDMP_PYTHON=${MDMP_PYTHON}
          bash ${CMAKE_CURRENT_SOURCE_DIR}/fullsize-generate.sh ${PROJECT_SOURCE_DIR} ${FULLSIZE_DIR})
set_tests_properties(fullsize_generate PROPERTIES FIXTURES_SETUP fullsize TIMEOUT 900 SKIP_RETURN_CODE 77)
foreach(variant FixedVariance LearnedVariance)
  add_test(NAME FullSize.Parity${variant} COMMAND mdmp_tests --gtest_filter=FullSize.Parity${variant})
  set_tests_properties(FullSize.Parity${variant} PROPERTIES FIXTURES_REQUIRED fullsize TIMEOUT 900
                       SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]")
  if(MDMP_HAVE_ONEDNN)
    add_test(NAME onednn.FullSize.Parity${variant} COMMAND mdmp_tests --gtest_filter=FullSize.Parity${variant})
    set_tests_properties(onednn.FullSize.Parity${variant} PROPERTIES FIXTURES_REQUIRED fullsize TIMEOUT 900 ENVIRONMENT MDMP_TEST_GEMM=onednn
                         SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]")
  endif()
endforeach()

# The include rules of the architecture (app -> render -> engine; engine folders one way).
add_test(NAME layering COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check-layering.sh ${PROJECT_SOURCE_DIR})
# Tests mirror the source tree (FOLDER/test-MODULE.cpp) and every test file is compiled.
add_test(NAME test_layout COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check-test-layout.sh ${PROJECT_SOURCE_DIR})

# C++-written results read back by the Python reader (numpy, no pickles).
add_test(NAME results_cross_check
  COMMAND ${CMAKE_COMMAND} -E env MDMP_PYTHON=${MDMP_PYTHON} PYTHONPATH=${PROJECT_SOURCE_DIR}/tools/tests:${PROJECT_SOURCE_DIR}/tools
          bash ${CMAKE_CURRENT_SOURCE_DIR}/results-cross-check.sh $<TARGET_FILE:mdmp> ${PROJECT_SOURCE_DIR})
set_tests_properties(results_cross_check PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)

# The Python tools' own tests (reference, converter).
add_test(NAME python_tools
  COMMAND ${MDMP_PYTHON} -m unittest discover -s tools/tests -t tools/tests
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(python_tools PROPERTIES TIMEOUT 600)

# The README's demo at reduced size: the built-in model on 01_01.bvh (assimp-testmodels), rendered
# headlessly; the check reads back every output.
if(TARGET mdmp_render)
  add_test(NAME demo_quick
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/demo-check.sh ${PROJECT_SOURCE_DIR} $<TARGET_FILE:mdmp> ${CMAKE_CURRENT_BINARY_DIR}/demo-quick)
  set_tests_properties(demo_quick PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600)
endif()

# Renderer tests (golden images, video round trips) live in tests/render/.
if(TARGET mdmp_render AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/render/CMakeLists.txt)
  add_subdirectory(render)
endif()

# Scripted renders (mdmp render SCRIPT.json).
if(TARGET mdmp_script)
  add_subdirectory(script)
endif()

# The viewer: its logic without a window, and mdmp view in a window under Xvfb.
if(TARGET mdmp_viewer_core)
  add_subdirectory(viewer)
endif()

# No data lost: predict, render and eval killed half-way and rerun; a full disk and a file size limit.
if(TARGET mdmp_render)
  add_test(NAME kill_and_full_disk COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/app/test-kill-and-full-disk.sh $<TARGET_FILE:mdmp>)
  set_tests_properties(kill_and_full_disk PROPERTIES TIMEOUT 600 SKIP_RETURN_CODE 77 ENVIRONMENT "LP_NUM_THREADS=1")
endif()

# cmake --install into a temporary prefix runs from there (mdmp --version, info builtin, view --headless).
add_test(NAME install_prefix COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/app/test-install.sh ${CMAKE_BINARY_DIR})
set_tests_properties(install_prefix PROPERTIES TIMEOUT 600 ENVIRONMENT "LP_NUM_THREADS=1")

# ThreadSanitizer (-DMDMP_TSAN=ON, build-tsan): the tests of the code that runs threads only, in one
# executable so the TSan build compiles nothing else: the thread pool, the engine thread, the frame
# writers' encoding threads, the frame loop's helper renderer, the viewer's prediction session and UI script
# (scripts/test.sh runs it).
if(MDMP_TSAN AND TARGET mdmp_viewer_core)
  add_executable(mdmp_tsan_tests
    engine/core/test-thread-pool.cpp
    engine/prediction/test-engine-thread.cpp
    render/test-frame-loop.cpp
    render/test-frame-writer.cpp
    viewer/test-predict-session.cpp
    viewer/test-ui-script.cpp
    support/demo-clip.cpp)
  target_link_libraries(mdmp_tsan_tests PRIVATE opencv_imgcodecs opencv_videoio mdmp_viewer_core GTest::gtest GTest::gtest_main nlohmann_json::nlohmann_json)
  target_compile_definitions(mdmp_tsan_tests PRIVATE
    MDMP_FIXTURES_DIR="${CMAKE_CURRENT_SOURCE_DIR}/fixtures"
    MDMP_GOLDEN_DIR="${CMAKE_CURRENT_SOURCE_DIR}/render/golden"
    MDMP_RENDER_TEST_OUT="${CMAKE_CURRENT_BINARY_DIR}/tsan-out"
    MDMP_BINARY="$<TARGET_FILE:mdmp>"
    MDMP_ASSETS_DIR="${PROJECT_SOURCE_DIR}/assets")
endif()
