# The surface and curve objects, built through the ABI from their .so files.
set(SB_SURFACE_PLUGINS flat_torus spun_knot roman_surface veronese_rp2 klein_bottle sphere ribbon cloth string4d fermat chain)
add_executable(test_surfaces surface_objects_test.cpp)
target_link_libraries(test_surfaces PRIVATE sb_loader sb_core GTest::gtest_main sb_warnings)
target_compile_definitions(test_surfaces PRIVATE SB_TEST_PLUGIN_DIR="${SB_PLUGIN_OUTPUT_DIR}")
add_dependencies(test_surfaces ${SB_SURFACE_PLUGINS})
gtest_discover_tests(test_surfaces TEST_PREFIX "surfaces." PROPERTIES LABELS unit DISCOVERY_TIMEOUT 30)
