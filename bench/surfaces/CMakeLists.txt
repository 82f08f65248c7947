# bench_surface_diagram: the broken surface diagram and its invariants (Fox colourings,
# Alexander polynomial) after a 4D view change, on the spun trefoil at ~2.8k triangles.
add_executable(bench_surface_diagram bench_surface_diagram.cpp)
target_include_directories(bench_surface_diagram PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../../tests/render_knots)  # knot_fixtures.h
target_link_libraries(bench_surface_diagram PRIVATE sb_loader sb_core benchmark::benchmark sb_warnings)
target_compile_definitions(bench_surface_diagram PRIVATE SB_BENCH_PLUGIN_DIR="${SB_PLUGIN_OUTPUT_DIR}")
add_dependencies(bench_surface_diagram spun_knot)
