# bench_render: per-frame host time, GL time and bytes uploaded vs triangle count, still
# and during continuous 4D rotation. Needs a display: run under xvfb-run -a.
add_executable(bench_render bench_render.cpp)
target_include_directories(bench_render PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../../tests/render)  # torus_fixture.h
target_link_libraries(bench_render PRIVATE sb_render benchmark::benchmark sb_warnings)

# bench_render_modes: frame time and host share of each visual mode at 10k,
# 100k, 1M triangles; transparency against plain. Plain main; under a minute.
add_executable(bench_render_modes bench_render_modes.cpp)
target_include_directories(bench_render_modes PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../../tests/render)
target_link_libraries(bench_render_modes PRIVATE sb_render sb_warnings)
