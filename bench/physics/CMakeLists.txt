# bench_physics: World::step on a 64x64 cloth with self-collision and a rigid sphere, and
# on a chain of 8 links (spheres ~2k triangles, ribbons ~1k), one thread.
add_executable(bench_physics bench_physics.cpp)
target_link_libraries(bench_physics PRIVATE sb_physics benchmark::benchmark sb_warnings)
target_include_directories(bench_physics PRIVATE ${CMAKE_SOURCE_DIR}/tests/core/physics)
# bench_physics_tick: the servo tick (lift holding a 64x64 cloth) while the physics runner
# steps the cloth in real time and the frame loop drags and publishes it, beside the bare
# tick in the same run.
add_executable(bench_physics_tick bench_physics_tick.cpp)
target_include_directories(bench_physics_tick PRIVATE ${CMAKE_SOURCE_DIR}/host/app ${CMAKE_SOURCE_DIR}/bench/sticky
                           ${CMAKE_SOURCE_DIR}/bench/servo)
target_link_libraries(bench_physics_tick PRIVATE sb_app sb_haptics sb_loader sb_core ${CMAKE_DL_LIBS} sb_warnings)
target_compile_definitions(bench_physics_tick PRIVATE SB_BENCH_PLUGIN_DIR="${SB_PLUGIN_OUTPUT_DIR}")
add_dependencies(bench_physics_tick simulated lift cloth)
