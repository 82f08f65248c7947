# bench_crossings: crossing_marks / cutaway recomputation per 4D view change (CPU part),
# on the spun trefoil and the Clifford torus at ~2.8k and ~100k triangles. No display needed.
add_executable(bench_crossings bench_crossings.cpp)
target_include_directories(bench_crossings PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../../tests/render_knots)  # knot_fixtures.h
target_link_libraries(bench_crossings PRIVATE sb_render sb_loader benchmark::benchmark sb_warnings)
target_compile_definitions(bench_crossings PRIVATE SB_BENCH_PLUGIN_DIR="${SB_PLUGIN_OUTPUT_DIR}")
add_dependencies(bench_crossings spun_knot flat_torus)
