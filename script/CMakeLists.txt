# mdmp_script: scripted renders (docs/script-format.md): a JSON script -> predictions -> multi-panel
# frames -> videos, PNG sequences, strips and contact sheets. Built on mdmp_render; no window system.
add_library(mdmp_script STATIC
  json-reader.cpp
  script-json.cpp
  script-inputs.cpp
  frame-cues.cpp
  camera-track.cpp
  panel-scene.cpp
  frame-sinks.cpp
  script-render.cpp
)
target_include_directories(mdmp_script PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(mdmp_script PUBLIC mdmp_render nlohmann_json::nlohmann_json)
