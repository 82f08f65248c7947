add_library(sb_core STATIC
  derived_data.cpp
  geometry_ops.cpp
  shadow_frame.cpp
  shadow_index.cpp
  sheet_crossings_worker.cpp
  so4.cpp
  thread_role.cpp
  surface_intersections.cpp
  knots/crossings.cpp
  knots/invariants.cpp
  knots/naming.cpp
)
target_include_directories(sb_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(sb_core PUBLIC sb_plugin_api glm::glm OpenMeshCore Threads::Threads PRIVATE sb_math sb_warnings
  sb_knot_census regina_engine)
add_subdirectory(export)
