# bench_physics: World::step on a 64x64 cloth with self-collision and a rigid sphere, and
# on a chain of 8 links (spheres ~2k triangles, ribbons ~1k), one thread.
add_executable(bench_physics bench_physics.cpp)
target_link_libraries(bench_physics PRIVATE sb_physics benchmark::benchmark sb_warnings)
target_include_directories(bench_physics PRIVATE ${CMAKE_SOURCE_DIR}/tests/core/physics)
