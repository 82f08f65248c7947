# The application's parts: workshop files (profiles, scenes) and what the host does with them.
add_executable(test_app_workshop_files_force_cap workshop_files_force_cap_test.cpp)
target_link_libraries(test_app_workshop_files_force_cap PRIVATE sb_app GTest::gtest_main nlohmann_json::nlohmann_json sb_warnings)
add_dependencies(test_app_workshop_files_force_cap shadowbench simulated flat_torus)
target_compile_definitions(test_app_workshop_files_force_cap PRIVATE SB_BIN="$<TARGET_FILE:shadowbench>")
gtest_discover_tests(test_app_workshop_files_force_cap DISCOVERY_TIMEOUT 60)
