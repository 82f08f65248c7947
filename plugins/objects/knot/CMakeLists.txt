sb_add_plugin(knot SOURCES knot.cpp)
target_link_libraries(knot PRIVATE sb_knot_curves sb_knot_census sb_knot_builder sb_knot_codes)
