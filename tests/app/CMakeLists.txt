# host/app: the scene and profile readers, atomic saves, the report's JSON, scene items
# refused with the file and line.
add_executable(test_app_workshop_files workshop_files_test.cpp report_test.cpp)
target_link_libraries(test_app_workshop_files PRIVATE sb_app GTest::gtest_main sb_warnings)
target_compile_definitions(test_app_workshop_files PRIVATE SB_TEST_PLUGIN_DIR="${SB_PLUGIN_OUTPUT_DIR}")
get_property(shipped GLOBAL PROPERTY SB_SHIPPED_PLUGINS)
add_dependencies(test_app_workshop_files ${shipped})
gtest_discover_tests(test_app_workshop_files PROPERTIES LABELS unit)
