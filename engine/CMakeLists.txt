add_library(mdmp_engine STATIC
  error.cpp
  npy.cpp
  safetensors.cpp
  model-config.cpp
  model.cpp
  thread-pool.cpp
  gemm.cpp
  kernels.cpp
  forward.cpp
  schedule.cpp
  noise.cpp
  sampler.cpp
  humanml.cpp
  humanml-features.cpp
  uncertainty.cpp
  metrics.cpp
  npz.cpp
  results.cpp
  sha256.cpp
  prediction.cpp
  engine-thread.cpp
)
target_include_directories(mdmp_engine PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(mdmp_engine
  PUBLIC Threads::Threads
  PRIVATE PkgConfig::OPENBLAS Eigen3::Eigen nlohmann_json::nlohmann_json)
# GCC 12 reports false maybe-uninitialized warnings inside its own AVX-512 intrinsics when Eigen inlines them.
set_source_files_properties(kernels.cpp PROPERTIES COMPILE_OPTIONS "-Wno-maybe-uninitialized")
