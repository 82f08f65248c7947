add_library(sb_app STATIC
  app.cpp
  app_ui.cpp
  app_workshop.cpp
  autosave.cpp
  commands.cpp
  cli.cpp
  crossing_passes.cpp
  demo.cpp
  frame_loop.cpp
  presenter.cpp
  profile_chooser.cpp
  report.cpp
  scene_info.cpp
  scene_edit_service.cpp
  scene_model.cpp
  part_diff.cpp
  scene_parts.cpp
  session.cpp
  object_path_service.cpp
  session_recording.cpp
  shadow_query_service.cpp
  station_link.cpp
  stop_signals.cpp
  view_centre_service.cpp
  workshop_files.cpp
  plugin_describe.cpp
  plugin_template.cpp
  plugin_validator.cpp
  plugin_checks.cpp
  plugin_checks_lifecycle.cpp
  plugin_checks_params.cpp
  plugin_checks_servo.cpp
  plugin_checks_structs.cpp
  plugin_checks_support.cpp
  plugin_reload.cpp
  physics_runner.cpp
)
# The replay device's trace format (header only) is also what --record writes.
target_include_directories(sb_app PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/.. ${CMAKE_CURRENT_SOURCE_DIR}
                           ${CMAKE_SOURCE_DIR}/devices/replay)
target_link_libraries(sb_app PUBLIC sb_loader sb_core sb_export sb_haptics sb_audio sb_render sb_read_file sb_oogl_reader sb_knot_census nlohmann_json::nlohmann_json glfw sb_physics
                      PRIVATE sb_warnings PkgConfig::MOSQUITTO PkgConfig::IMGUI)

add_executable(shadowbench main.cpp)
target_link_libraries(shadowbench PRIVATE sb_app sb_warnings)
