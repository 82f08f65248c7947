configure_file(config.h.in ${CMAKE_CURRENT_BINARY_DIR}/config.h @ONLY)
add_library(sb_loader STATIC
  plugin_registry.cpp
  audio_view.cpp
  host_context.cpp
  host_log.cpp
  instances.cpp
  plugin_watch.cpp
)
target_include_directories(sb_loader PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/.. ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(sb_loader PUBLIC sb_core sb_plugin_api ${CMAKE_DL_LIBS} PRIVATE sb_warnings)
