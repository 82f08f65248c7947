# bench_edit: refit, drag latency, the sticky tick while the view turns and an item is
# dragged (beside the bare tick), the 1M index build, and the publish of one physics frame
# (every vertex moved) of a 64x64 cloth and of the 1M surface, all printed in one run.
add_executable(bench_edit bench_edit.cpp)
target_include_directories(bench_edit PRIVATE ${CMAKE_SOURCE_DIR}/host/app ${CMAKE_SOURCE_DIR}/bench/sticky ${CMAKE_SOURCE_DIR}/bench/servo)
target_link_libraries(bench_edit PRIVATE sb_app sb_haptics sb_loader sb_core ${CMAKE_DL_LIBS} sb_warnings)
target_compile_definitions(bench_edit PRIVATE SB_BENCH_PLUGIN_DIR="${SB_PLUGIN_OUTPUT_DIR}")
add_dependencies(bench_edit simulated sticky flat_torus cloth)
