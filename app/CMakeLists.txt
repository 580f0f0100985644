add_executable(mdmp main.cpp builtin-assets.cpp)
target_link_libraries(mdmp PRIVATE mdmp_engine)
target_include_directories(mdmp PRIVATE ${PROJECT_SOURCE_DIR})

# The default model (assets/models/mdmp-cmu22-small.md) and the GloVe vocabulary are compiled in
# with .incbin, so `mdmp predict` needs no files. Without the model file the build still works and
# `--model FILE` is required.
enable_language(ASM)
set(MDMP_BUILTIN_MODEL "${PROJECT_SOURCE_DIR}/assets/models/mdmp-cmu22-small.safetensors" CACHE FILEPATH "model compiled into mdmp as its default")
set(MDMP_VOCAB_FILE "${PROJECT_SOURCE_DIR}/assets/text/glove-100d.vocab")
if(EXISTS "${MDMP_BUILTIN_MODEL}")
  set(MDMP_MODEL_INCBIN "    .incbin \"${MDMP_BUILTIN_MODEL}\"")
  set(embedded ${MDMP_BUILTIN_MODEL} ${MDMP_VOCAB_FILE})
else()
  message(STATUS "mdmp: no ${MDMP_BUILTIN_MODEL}; building without a built-in model")
  set(MDMP_MODEL_INCBIN "")
  set(embedded ${MDMP_VOCAB_FILE})
endif()
configure_file(builtin-assets.S.in ${CMAKE_CURRENT_BINARY_DIR}/builtin-assets.S @ONLY)
set_source_files_properties(${CMAKE_CURRENT_BINARY_DIR}/builtin-assets.S PROPERTIES OBJECT_DEPENDS "${embedded}")
target_sources(mdmp PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/builtin-assets.S)

# The renderer's command lives in render-command.cpp beside main.cpp.
if(TARGET mdmp_render)
  target_sources(mdmp PRIVATE render-command.cpp)
  target_link_libraries(mdmp PRIVATE mdmp_render)
  target_compile_definitions(mdmp PRIVATE MDMP_HAVE_RENDER=1)
endif()
