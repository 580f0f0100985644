# mdmp_viewer_core: the viewer's logic without a window (state, timeline, camera, scene, prediction session,
# UI scripts, the headless fallback); tested by tests/viewer. The window target builds on it.
add_library(mdmp_viewer_core STATIC
  timeline.cpp
  orbit-camera.cpp
  view-scene.cpp
  predict-session.cpp
  ui-script.cpp
  offline-view.cpp
)
target_include_directories(mdmp_viewer_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(mdmp_viewer_core PUBLIC mdmp_render nlohmann_json::nlohmann_json Threads::Threads)

# mdmp_viewer: the window (GLFW), the UI (Dear ImGui with its GLFW and OpenGL3 backends, which Debian ships
# as sources) and the main loop of `mdmp view`.
pkg_check_modules(GLFW3 REQUIRED IMPORTED_TARGET glfw3)
pkg_check_modules(IMGUI REQUIRED IMPORTED_TARGET imgui)
set(MDMP_IMGUI_BACKENDS /usr/share/doc/libimgui-dev/examples/backends CACHE PATH "Dear ImGui backend sources")
add_library(mdmp_viewer STATIC
  window.cpp
  imgui-layer.cpp
  panels.cpp
  settings.cpp
  export.cpp
  viewer-app.cpp
  viewer.cpp
  ${MDMP_IMGUI_BACKENDS}/imgui_impl_glfw.cpp
  ${MDMP_IMGUI_BACKENDS}/imgui_impl_opengl3.cpp
)
target_include_directories(mdmp_viewer PRIVATE /usr/include/imgui/backends)
target_link_libraries(mdmp_viewer PUBLIC mdmp_viewer_core PkgConfig::GLFW3 PkgConfig::IMGUI ${CMAKE_DL_LIBS})
# The backends are third-party code: no -Wextra noise from them. ImGui 1.86's GL loader declares its
# function table as ptr[53] beside a struct of 54 entries and fills all 54 (inside the union, but past
# the array's bound for UBSan); the bounds check is off for that file only.
set_source_files_properties(${MDMP_IMGUI_BACKENDS}/imgui_impl_glfw.cpp PROPERTIES COMPILE_OPTIONS "-w")
set_source_files_properties(${MDMP_IMGUI_BACKENDS}/imgui_impl_opengl3.cpp PROPERTIES COMPILE_OPTIONS "-w;-fno-sanitize=bounds")
