# Unit tests of host/loader: the host log and each instance's view of the host services.
function(sb_add_loader_test name)
  add_executable(test_loader_${name} ${name}_test.cpp)
  target_link_libraries(test_loader_${name} PRIVATE sb_loader GTest::gtest_main Threads::Threads sb_warnings)
  gtest_discover_tests(test_loader_${name} TEST_PREFIX "loader." DISCOVERY_TIMEOUT 30)
endfunction()

sb_add_loader_test(host_log)
sb_add_loader_test(audio_view)
