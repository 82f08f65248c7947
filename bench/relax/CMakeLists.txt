# bench_relax: the bead model with its exact no-passage check, 1000 steps of a 1000-bead
# catalogue knot on one core.
add_executable(bench_relax bench_relax.cpp)
target_link_libraries(bench_relax PRIVATE sb_bead_relax sb_knot_curves benchmark::benchmark sb_warnings)
