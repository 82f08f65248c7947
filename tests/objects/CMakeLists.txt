add_executable(test_objects_curves knot_objects_test.cpp)
target_link_libraries(test_objects_curves PRIVATE sb_loader sb_core GTest::gtest_main sb_warnings)
target_compile_definitions(test_objects_curves PRIVATE SB_TEST_PLUGIN_DIR="${SB_PLUGIN_OUTPUT_DIR}")
add_dependencies(test_objects_curves torus_knot knot link)
gtest_discover_tests(test_objects_curves PROPERTIES LABELS unit)

# Every shipped object built at its largest parameters stays within the item budget.
add_executable(test_objects_limits object_limits_test.cpp)
target_link_libraries(test_objects_limits PRIVATE sb_loader sb_core GTest::gtest_main sb_warnings)
target_compile_definitions(test_objects_limits PRIVATE SB_TEST_PLUGIN_DIR="${SB_PLUGIN_OUTPUT_DIR}"
                           SB_TEST_ASSETS="${SB_ASSETS_DIR}")
get_property(shipped GLOBAL PROPERTY SB_SHIPPED_PLUGINS)
add_dependencies(test_objects_limits ${shipped})
gtest_discover_tests(test_objects_limits PROPERTIES LABELS unit)
