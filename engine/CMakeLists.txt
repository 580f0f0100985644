add_library(mdmp_engine STATIC
  error.cpp
  atomic-file.cpp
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
  bvh.cpp
  bvh-export.cpp
  dataset.cpp
  text-encoder.cpp
  uncertainty.cpp
  metrics.cpp
  npz.cpp
  results.cpp
  sha256.cpp
  prediction.cpp
  engine-thread.cpp
)
target_include_directories(mdmp_engine PUBLIC ${PROJECT_SOURCE_DIR})
# Assets (the text-encoder vocabulary) are found in the source tree unless MDMP_ASSETS names a folder.
target_compile_definitions(mdmp_engine PRIVATE MDMP_SOURCE_ASSETS="${PROJECT_SOURCE_DIR}/assets")
target_link_libraries(mdmp_engine
  PUBLIC Threads::Threads
  PRIVATE PkgConfig::OPENBLAS Eigen3::Eigen nlohmann_json::nlohmann_json ZLIB::ZLIB)
# GCC 12 reports false maybe-uninitialized warnings inside its own AVX-512 intrinsics when Eigen inlines them.
set_source_files_properties(kernels.cpp bvh-export.cpp PROPERTIES COMPILE_OPTIONS "-Wno-maybe-uninitialized")

# Joint maps from assets/maps are compiled in, so retargeting needs no files at run time.
file(GLOB MDMP_MAP_FILES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/assets/maps/*.json)
set(MAPS_CPP "// Generated from assets/maps/*.json at configure time.\nnamespace mdmp {\nextern const char * const builtin_maps_json[] = {\n")
foreach(f ${MDMP_MAP_FILES})
  file(READ ${f} content)
  string(APPEND MAPS_CPP "R\"mdmpmap(${content})mdmpmap\",\n")
endforeach()
list(LENGTH MDMP_MAP_FILES n_maps)
string(APPEND MAPS_CPP "};\nextern const int builtin_maps_count = ${n_maps};\n}\n")
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/builtin-maps.cpp.in "${MAPS_CPP}")
configure_file(${CMAKE_CURRENT_BINARY_DIR}/builtin-maps.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/builtin-maps.cpp COPYONLY)
target_sources(mdmp_engine PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/builtin-maps.cpp retarget.cpp)
