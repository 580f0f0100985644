add_executable(mdmp main.cpp info-command.cpp convert-command.cpp predict-command.cpp eval-command.cpp)
target_link_libraries(mdmp PRIVATE mdmp_engine nlohmann_json::nlohmann_json)
target_include_directories(mdmp PRIVATE ${PROJECT_SOURCE_DIR})
# `mdmp --version` prints the project version.
target_compile_definitions(mdmp PRIVATE MDMP_VERSION="${PROJECT_VERSION}")

# The renderer's command lives in render-command.cpp beside main.cpp.
if(TARGET mdmp_render)
  target_sources(mdmp PRIVATE render-command.cpp)
  target_link_libraries(mdmp PRIVATE mdmp_render mdmp_script)
  target_compile_definitions(mdmp PRIVATE MDMP_HAVE_RENDER=1)
endif()

# The viewer's command (mdmp view) when the viewer is built.
if(TARGET mdmp_viewer)
  target_sources(mdmp PRIVATE view-command.cpp)
  target_link_libraries(mdmp PRIVATE mdmp_viewer)
  target_compile_definitions(mdmp PRIVATE MDMP_HAVE_VIEWER=1)
endif()
