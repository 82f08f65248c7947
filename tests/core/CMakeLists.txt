# Unit tests of host/core, one executable per source file; ctest names start "core.".
function(sb_add_core_test name)
  add_executable(test_core_${name} ${name}_test.cpp)
  target_link_libraries(test_core_${name} PRIVATE sb_core GTest::gtest_main Threads::Threads sb_warnings)
  gtest_discover_tests(test_core_${name} TEST_PREFIX "core." DISCOVERY_TIMEOUT 30)
endfunction()

sb_add_core_test(so4)
sb_add_core_test(thread_role)
sb_add_core_test(geometry_ops)
sb_add_core_test(shadow_frame)
sb_add_core_test(derived_data)
add_subdirectory(knots)
sb_add_core_test(surface_intersections)
