# bench_knots: naming a knot in a new view (analysis, invariants, census lookup) and building
# a census knot from its code. No display needed.
add_executable(bench_knots bench_knots.cpp)
target_link_libraries(bench_knots PRIVATE sb_core sb_knot_census sb_knot_builder sb_knot_codes benchmark::benchmark
                      sb_warnings)
target_compile_definitions(bench_knots PRIVATE SB_KNOT_CENSUS="${SB_KNOT_CENSUS_TSV}")
add_dependencies(bench_knots knot_census_table)
