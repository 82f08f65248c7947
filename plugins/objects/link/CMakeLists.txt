sb_add_plugin(link SOURCES link.cpp)
target_link_libraries(link PRIVATE sb_knot_curves sb_knot_builder sb_knot_codes)
