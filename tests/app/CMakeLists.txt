# Tests of host/app: the scene model's loading cost and the stop signals.
add_executable(test_app_scene_model scene_model_test.cpp stop_signals_test.cpp)
target_link_libraries(test_app_scene_model PRIVATE sb_app GTest::gtest_main sb_warnings)
target_compile_definitions(test_app_scene_model PRIVATE SB_TEST_PLUGIN_DIR="${SB_PLUGIN_OUTPUT_DIR}")
add_dependencies(test_app_scene_model flat_torus torus_knot)
gtest_discover_tests(test_app_scene_model TEST_PREFIX "app." PROPERTIES LABELS unit)
