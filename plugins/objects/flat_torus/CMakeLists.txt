sb_add_plugin(flat_torus SOURCES flat_torus.cpp)
target_link_libraries(flat_torus PRIVATE sb_surface_grid)
