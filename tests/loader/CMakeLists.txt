# Unit tests of host/loader: the host log and each instance's view of the host services.
function(sb_add_loader_test name)
  add_executable(test_loader_${name} ${name}_test.cpp)
  target_link_libraries(test_loader_${name} PRIVATE sb_loader GTest::gtest_main Threads::Threads sb_warnings)
  gtest_discover_tests(test_loader_${name} TEST_PREFIX "loader." DISCOVERY_TIMEOUT 30)
endfunction()

sb_add_loader_test(host_log)
sb_add_loader_test(audio_view)
# Object geometry checks against the fixture that emits each kind of bad part.
sb_add_loader_test(instances)
target_compile_definitions(test_loader_instances PRIVATE SB_TEST_BAD_GEOMETRY_SO="$<TARGET_FILE:test_bad_geometry>"
                           SB_TEST_BAD_PARAMS_SO="$<TARGET_FILE:test_bad_params>"
                           SB_TEST_PLUGIN_DIR="${SB_PLUGIN_OUTPUT_DIR}" SB_TEST_ASSETS="${SB_ASSETS_DIR}"
                           SB_TEST_MESHVIEW="${CMAKE_SOURCE_DIR}/tests/data/meshview")
get_property(shipped GLOBAL PROPERTY SB_SHIPPED_PLUGINS)
add_dependencies(test_loader_instances test_bad_geometry test_bad_params ${shipped})
