# mdmp_render: headless EGL/OpenGL renderer (docs/rendering.md). Links EGL, OpenCV and FreeType; every GL
# entry point is loaded through eglGetProcAddress, so libGL is not linked.
set(OpenGL_GL_PREFERENCE GLVND)
find_package(OpenGL COMPONENTS EGL)
# The product links OpenCV's core and imgproc only: imgcodecs and videoio pull in about 220 shared
# libraries (DICOM, GDAL, GStreamer ...) whose loading alone cost 0.3 s per `mdmp` run. The tests use them.
find_package(OpenCV COMPONENTS core imgproc imgcodecs videoio)
find_package(Freetype)
if(NOT OpenGL_EGL_FOUND OR NOT OpenCV_FOUND OR NOT FREETYPE_FOUND)
  message(WARNING "mdmp_render is not built: needs EGL, OpenCV and FreeType (bash scripts/install-deps.sh)")
  return()
endif()

# Shaders from shaders/ are compiled in (as engine/ does for assets/maps).
file(GLOB MDMP_SHADER_FILES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/shaders/*.vert ${PROJECT_SOURCE_DIR}/shaders/*.frag)
set(SHADERS_CPP "// Generated from shaders/ at configure time.\n#include \"render/shaders.h\"\n#include <cstring>\nnamespace mdmp::render {\nnamespace {\nstruct entry { const char * name; const char * source; };\nconst entry shaders[] = {\n")
foreach(f ${MDMP_SHADER_FILES})
  file(READ ${f} content)
  get_filename_component(name ${f} NAME)
  string(APPEND SHADERS_CPP "{\"${name}\", R\"mdmpglsl(${content})mdmpglsl\"},\n")
endforeach()
string(APPEND SHADERS_CPP "};\n}\nconst char * shader_source(const char * name) {\n  for (const entry & e : shaders) if (std::strcmp(e.name, name) == 0) return e.source;\n  return nullptr;\n}\n}\n")
# Editing a shader re-runs the configure step, which regenerates the embedded sources.
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${MDMP_SHADER_FILES})
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/embedded-shaders.cpp.in "${SHADERS_CPP}")
configure_file(${CMAKE_CURRENT_BINARY_DIR}/embedded-shaders.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/embedded-shaders.cpp COPYONLY)

add_library(mdmp_render STATIC
  egl-context.cpp
  gl.cpp
  gl-state.cpp
  renderer.cpp
  renderer-resources.cpp
  renderer-layer.cpp
  renderer-translucent.cpp
  shaders.cpp
  text.cpp
  text-layer.cpp
  frame-loop.cpp
  frame-writer.cpp
  png-encoder.cpp
  png-reader.cpp
  video-encoder.cpp
  mp4-muxer.cpp
  yuv-convert.cpp
  plot.cpp
  build-scene.cpp
  body-pass.cpp
  body-scene.cpp
  render-job.cpp
  canvas.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/embedded-shaders.cpp
)
target_include_directories(mdmp_render PUBLIC ${PROJECT_SOURCE_DIR} ${OpenCV_INCLUDE_DIRS})
target_link_libraries(mdmp_render
  PUBLIC mdmp_engine opencv_core opencv_imgproc
  PRIVATE OpenGL::EGL Freetype::Freetype Threads::Threads)
# An optional library by its header and name: linked and MDMP_HAVE_<NAME> defined when both are found.
function(mdmp_optional_library name header library found)
  find_path(MDMP_${name}_INCLUDE ${header})
  find_library(MDMP_${name}_LIBRARY ${library})
  if(MDMP_${name}_INCLUDE AND MDMP_${name}_LIBRARY)
    target_include_directories(mdmp_render PRIVATE ${MDMP_${name}_INCLUDE})
    target_link_libraries(mdmp_render PRIVATE ${MDMP_${name}_LIBRARY})
    target_compile_definitions(mdmp_render PRIVATE MDMP_HAVE_${name})
    set(${found} TRUE PARENT_SCOPE)
  else()
    set(${found} FALSE PARENT_SCOPE)
  endif()
endfunction()
# PNG frames are deflated with libdeflate when it is there (libdeflate-dev, which libtiff-dev and so
# libopencv-dev pull in); else with libpng's writer (render/png-encoder.h). libpng reads PNGs back.
find_package(PNG REQUIRED)
target_link_libraries(mdmp_render PRIVATE PNG::PNG)
mdmp_optional_library(LIBDEFLATE libdeflate.h deflate have_libdeflate)
if(NOT have_libdeflate)
  message(STATUS "libdeflate not found: PNG frames use libpng's zlib encoder (slower, larger)")
endif()
# MP4s are encoded with libx264 directly when it is there (libx264-dev) and muxed by render/mp4-muxer.cpp:
# x264's preset is then ours, and `mdmp` does not load FFmpeg's libraries, whose ~130 shared libraries took
# 50 ms at every start. Else through OpenCV's writer. The RGBA to YUV conversion is render/yuv-convert.cpp's.
mdmp_optional_library(X264 x264.h x264 have_x264)
if(NOT have_x264)
  target_link_libraries(mdmp_render PRIVATE opencv_videoio)
  message(STATUS "libx264 not found (libx264-dev): MP4s go through OpenCV's VideoWriter (x264 at its default preset, slower)")
endif()
target_compile_definitions(mdmp_render PRIVATE MDMP_DEFAULT_FONT="/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf")

if(MDMP_BUILD_BENCH)
  add_executable(mdmp_bench_render ${PROJECT_SOURCE_DIR}/bench/bench-render.cpp ${PROJECT_SOURCE_DIR}/tests/support/demo-clip.cpp)
  target_link_libraries(mdmp_bench_render PRIVATE mdmp_render)
  add_executable(mdmp_bench_bodies ${PROJECT_SOURCE_DIR}/bench/bench-bodies.cpp ${PROJECT_SOURCE_DIR}/tests/support/demo-clip.cpp)
  target_link_libraries(mdmp_bench_bodies PRIVATE mdmp_render)
endif()
