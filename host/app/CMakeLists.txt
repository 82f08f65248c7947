add_library(sb_app STATIC
  app.cpp
  app_ui.cpp
  commands.cpp
  cli.cpp
  crossing_passes.cpp
  frame_loop.cpp
  report.cpp
  scene_info.cpp
  scene_edit_service.cpp
  scene_model.cpp
  scene_parts.cpp
  session.cpp
  shadow_query_service.cpp
  stop_signals.cpp
  view_centre_service.cpp
  workshop_files.cpp
)
# The replay device's trace format (header only) is also what --record writes.
target_include_directories(sb_app PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/.. ${CMAKE_CURRENT_SOURCE_DIR}
                           ${CMAKE_SOURCE_DIR}/devices/replay)
target_link_libraries(sb_app PUBLIC sb_loader sb_core sb_export sb_haptics sb_audio sb_render sb_read_file sb_oogl_reader nlohmann_json::nlohmann_json glfw
                      PRIVATE sb_warnings)

add_executable(shadowbench main.cpp)
target_link_libraries(shadowbench PRIVATE sb_app sb_warnings)
