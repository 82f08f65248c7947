# Unit tests of the host services in host/app, called as plugins call them (through the
# ABI interfaces), from the threads plugins call them from.
function(sb_add_app_test name)
  add_executable(test_app_${name} ${name}_test.cpp)
  target_link_libraries(test_app_${name} PRIVATE sb_app GTest::gtest_main Threads::Threads sb_warnings)
  gtest_discover_tests(test_app_${name} TEST_PREFIX "app." DISCOVERY_TIMEOUT 30)
endfunction()

sb_add_app_test(scene_service)
sb_add_app_test(shadow_query_service)
