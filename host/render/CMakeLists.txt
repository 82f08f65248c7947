# sb_render: window, GPU 4D->3D renderer, overlay, view control, ImGui panels, screenshots.
# GL entry points come from Mesa's libGL via GL_GLEXT_PROTOTYPES (render/gl.h): no loader.

# Shaders live in assets/shaders and are embedded into the library at build time.
set(SB_SHADERS
  ${SB_ASSETS_DIR}/shaders/project4.glsl
  ${SB_ASSETS_DIR}/shaders/surface.vert
  ${SB_ASSETS_DIR}/shaders/surface.frag
  ${SB_ASSETS_DIR}/shaders/shade.glsl
  ${SB_ASSETS_DIR}/shaders/screen.vert
  ${SB_ASSETS_DIR}/shaders/composite.frag
  ${SB_ASSETS_DIR}/shaders/curve.vert
  ${SB_ASSETS_DIR}/shaders/flat.frag
  ${SB_ASSETS_DIR}/shaders/overlay.vert
  ${SB_ASSETS_DIR}/shaders/overlay.frag
)
set(SB_SHADERS_CPP ${CMAKE_CURRENT_BINARY_DIR}/shader_sources.cpp)
add_custom_command(
  OUTPUT ${SB_SHADERS_CPP}
  COMMAND ${CMAKE_COMMAND} "-DOUT=${SB_SHADERS_CPP}" "-DINPUTS=${SB_SHADERS}"
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_shaders.cmake
  DEPENDS ${SB_SHADERS} ${CMAKE_CURRENT_SOURCE_DIR}/embed_shaders.cmake
  COMMENT "Embedding GLSL shaders"
  VERBATIM
)

add_library(sb_render STATIC
  camera.cpp
  gl_util.cpp
  overlay.cpp
  render_options.cpp
  renderer.cpp
  screenshot.cpp
  tube.cpp
  ui_panels.cpp
  view_controller.cpp
  window.cpp
  knot_diagram.cpp
  crossing_marks.cpp
  best_view.cpp
  progress.cpp
  ${SB_SHADERS_CPP}
)
target_include_directories(sb_render PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
# Debian's libimgui.a carries the glfw and opengl3 backends; their headers sit apart.
target_include_directories(sb_render SYSTEM PRIVATE /usr/include/imgui/backends /usr/include/stb)
target_link_libraries(sb_render
  PUBLIC sb_core sb_plugin_api glm::glm nlohmann_json::nlohmann_json PkgConfig::IMGUI glfw OpenGL::GL
  PRIVATE sb_warnings)
# The best-view search scores a few thousand candidate diagrams while the user waits; it
# is optimised in every build so debug builds (and their tests) stay usable.
set_source_files_properties(best_view.cpp PROPERTIES COMPILE_OPTIONS "-O2")
