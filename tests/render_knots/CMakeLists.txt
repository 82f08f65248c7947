# Tests of the knot_diagram, crossing_marks/cutaway and best-view parts of host/render.
# The e2e ones need a display (run under xvfb-run -a) and skip with a message without one.
add_executable(test_render_knots_math best_view_test.cpp)
target_link_libraries(test_render_knots_math PRIVATE sb_render sb_loader sb_knot_curves GTest::gtest_main sb_warnings)
gtest_discover_tests(test_render_knots_math TEST_PREFIX "render_knots." DISCOVERY_TIMEOUT 30
                     PROPERTIES LABELS unit)

add_executable(test_render_knots_e2e knot_diagram_test.cpp crossing_marks_test.cpp colouring_test.cpp)
target_link_libraries(test_render_knots_e2e PRIVATE sb_render sb_loader GTest::gtest_main sb_warnings)
target_compile_definitions(test_render_knots_e2e PRIVATE SB_TEST_PLUGIN_DIR="${SB_PLUGIN_OUTPUT_DIR}")
add_dependencies(test_render_knots_e2e spun_knot sphere)
gtest_discover_tests(test_render_knots_e2e TEST_PREFIX "render_knots." DISCOVERY_TIMEOUT 30
                     PROPERTIES LABELS e2e)
