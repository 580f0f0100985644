add_library(mdmp_engine STATIC
  core/atomic-file.cpp core/error.cpp core/option-table.cpp core/sha256.cpp core/thread-pool.cpp
  formats/npy.cpp formats/npz.cpp formats/safetensors.cpp
  network/attention.cpp network/forward.cpp network/gemm.cpp network/gemm-backend.cpp network/gemm-onednn.cpp network/kernels.cpp network/model-config.cpp network/model.cpp
  diffusion/box-muller.cpp diffusion/noise.cpp diffusion/sampler.cpp diffusion/schedule.cpp
  motion/bvh-export.cpp motion/bvh.cpp motion/humanml-features.cpp motion/humanml.cpp motion/joint-rotations.cpp
  prediction/engine-thread.cpp prediction/metrics.cpp prediction/pipeline.cpp prediction/prediction.cpp prediction/prefix-join.cpp prediction/results.cpp prediction/text-encoder.cpp prediction/uncertainty.cpp
  body/body-pose.cpp body/body-rig.cpp body/bone-map.cpp body/procedural-body.cpp body/rig-loader.cpp body/mesh-export.cpp
  evaluation/calibration.cpp evaluation/coverage.cpp evaluation/dataset.cpp evaluation/eval-items.cpp evaluation/horizon-metrics.cpp evaluation/item-metrics.cpp evaluation/item-record.cpp evaluation/npss.cpp evaluation/report.cpp evaluation/sparsification.cpp
)
target_include_directories(mdmp_engine PUBLIC ${PROJECT_SOURCE_DIR})
# Assets (the text-encoder vocabulary) are found in the source tree unless MDMP_ASSETS names a folder.
target_compile_definitions(mdmp_engine PRIVATE MDMP_SOURCE_ASSETS="${PROJECT_SOURCE_DIR}/assets")
target_link_libraries(mdmp_engine
  PUBLIC Threads::Threads
  PRIVATE PkgConfig::OPENBLAS Eigen3::Eigen nlohmann_json::nlohmann_json ZLIB::ZLIB)
# GCC 12 reports false maybe-uninitialized warnings inside its own AVX-512 intrinsics when Eigen inlines them.
if(MDMP_HAVE_ONEDNN)
  # Debian's oneDNN threads through OpenMP (libgomp); gemm-onednn.cpp sets each caller's team size to 1.
  target_include_directories(mdmp_engine PRIVATE ${DNNL_INCLUDE_DIR})
  target_link_libraries(mdmp_engine PRIVATE ${DNNL_LIBRARY} gomp)
  set_source_files_properties(network/gemm-onednn.cpp PROPERTIES COMPILE_DEFINITIONS MDMP_HAVE_ONEDNN=1)
endif()
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  # Eigen and intrinsics: GCC 12's AVX-512 headers make _mm512_undefined_ps() from a self-initialised
  # variable, which -W(maybe-)uninitialized reports once inlined (under the sanitizers too).
  set_source_files_properties(network/kernels.cpp network/attention.cpp diffusion/box-muller.cpp motion/bvh-export.cpp motion/joint-rotations.cpp body/body-pose.cpp
                              body/mesh-export.cpp PROPERTIES COMPILE_OPTIONS "-Wno-maybe-uninitialized;-Wno-uninitialized")
endif()

# Rigged meshes are read with assimp (libassimp-dev) when it is there; without it only the procedural body.
find_package(assimp QUIET)
if(assimp_FOUND)
  target_link_libraries(mdmp_engine PRIVATE assimp::assimp)
  set_source_files_properties(body/rig-loader.cpp PROPERTIES COMPILE_DEFINITIONS MDMP_HAVE_ASSIMP=1)
else()
  message(STATUS "assimp not found (libassimp-dev): bodies are procedural only")
endif()

# JSON assets compiled in as raw strings, so the program needs no files at run time: every
# assets/FOLDER/*.json becomes NS::ARRAY[] and NS::COUNT in OUT.cpp. Editing one re-runs the configure step.
function(mdmp_embed_json folder ns array count out)
  file(GLOB files CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/assets/${folder}/*.json)
  set(cpp "// Generated from assets/${folder}/*.json at configure time.\nnamespace ${ns} {\nextern const char * const ${array}[] = {\n")
  foreach(f ${files})
    file(READ ${f} content)
    string(APPEND cpp "R\"mdmpmap(${content})mdmpmap\",\n")
  endforeach()
  list(LENGTH files n)
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${files})
  string(APPEND cpp "};\nextern const int ${count} = ${n};\n}\n")
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/${out}.cpp.in "${cpp}")
  configure_file(${CMAKE_CURRENT_BINARY_DIR}/${out}.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/${out}.cpp COPYONLY)
  target_sources(mdmp_engine PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/${out}.cpp)
endfunction()
mdmp_embed_json(bodies mdmp::body builtin_bone_maps_json builtin_bone_maps_count builtin-bone-maps) # bone maps of rigged bodies
mdmp_embed_json(maps mdmp builtin_maps_json builtin_maps_count builtin-maps)                        # joint maps for retargeting
target_sources(mdmp_engine PRIVATE motion/retarget.cpp)

# The default model (assets/models/mdmp-cmu22-small.md) and the GloVe vocabulary are compiled into the
# engine with .incbin, so every target (mdmp, tests, benchmarks, later the viewer) runs without files.
# Without the model file the build still works and a model file is required.
enable_language(ASM)
set(MDMP_BUILTIN_MODEL "${PROJECT_SOURCE_DIR}/assets/models/mdmp-cmu22-small.safetensors" CACHE FILEPATH "model compiled in as the default")
set(MDMP_VOCAB_FILE "${PROJECT_SOURCE_DIR}/assets/text/glove-100d.vocab")
if(EXISTS "${MDMP_BUILTIN_MODEL}")
  set(MDMP_MODEL_INCBIN "    .incbin \"${MDMP_BUILTIN_MODEL}\"")
  set(embedded ${MDMP_BUILTIN_MODEL} ${MDMP_VOCAB_FILE})
else()
  message(STATUS "mdmp: no ${MDMP_BUILTIN_MODEL}; building without a built-in model")
  set(MDMP_MODEL_INCBIN "")
  set(embedded ${MDMP_VOCAB_FILE})
endif()
configure_file(prediction/builtin-assets.S.in ${CMAKE_CURRENT_BINARY_DIR}/builtin-assets.S @ONLY)
set_source_files_properties(${CMAKE_CURRENT_BINARY_DIR}/builtin-assets.S PROPERTIES OBJECT_DEPENDS "${embedded}")
target_sources(mdmp_engine PRIVATE prediction/builtin-assets.cpp ${CMAKE_CURRENT_BINARY_DIR}/builtin-assets.S)
