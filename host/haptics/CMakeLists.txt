# sb_haptics: the servo loop, the safety filter, the device calibration and the crash guard.
add_library(sb_haptics STATIC
  calibration.cpp
  crash_guard.cpp
  safety_filter.cpp
  realtime_thread.cpp
  servo_loop.cpp
)
target_include_directories(sb_haptics PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(sb_haptics PUBLIC sb_core sb_plugin_api Threads::Threads PRIVATE sb_warnings)
