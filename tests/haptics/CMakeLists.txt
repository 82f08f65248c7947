# Haptics tests: the safety filter, calibration and the servo loop in lockstep with the
# simulated device and the fixture modes, loaded from their built .so files.
set(SB_SIM_INCLUDE ${CMAKE_CURRENT_SOURCE_DIR}/../../devices/simulated)
function(sb_add_haptics_test name)
  add_executable(test_haptics_${name} ${name}_test.cpp)
  target_include_directories(test_haptics_${name} PRIVATE ${SB_SIM_INCLUDE})
  target_link_libraries(test_haptics_${name} PRIVATE sb_haptics GTest::gtest_main ${CMAKE_DL_LIBS} sb_warnings)
  target_compile_definitions(test_haptics_${name} PRIVATE
    SB_TEST_SIMULATED_SO="$<TARGET_FILE:simulated>"
    SB_TEST_HUGE_FORCE_SO="$<TARGET_FILE:test_huge_force>"
    SB_TEST_NAN_FORCE_SO="$<TARGET_FILE:test_nan_force>"
    SB_TEST_ALTERNATING_SO="$<TARGET_FILE:test_alternating>"
    SB_TEST_SLEEPER_SO="$<TARGET_FILE:test_sleeper>")
  add_dependencies(test_haptics_${name} simulated test_huge_force test_nan_force test_alternating test_sleeper)
  add_test(NAME test_haptics_${name} COMMAND test_haptics_${name})
endfunction()
sb_add_haptics_test(safety_filter)
sb_add_haptics_test(calibration)
sb_add_haptics_test(servo_loop)
sb_add_haptics_test(servo_loop_safety)
sb_add_haptics_test(crash_guard)
target_include_directories(test_haptics_crash_guard PRIVATE ${CMAKE_SOURCE_DIR}/devices/replay)
target_link_libraries(test_haptics_crash_guard PRIVATE sb_read_file)  # trace.h
# Devices whose reads block or keep failing (an in-process wrapper of the simulated one).
sb_add_haptics_test(device_failure)
sb_add_haptics_test(realtime_thread)
# The view centre (sb.view_centre.v1): the loop's mapping and the app's service.
sb_add_haptics_test(view_centre)
target_sources(test_haptics_view_centre PRIVATE ${CMAKE_SOURCE_DIR}/host/app/view_centre_service.cpp)
target_include_directories(test_haptics_view_centre PRIVATE ${CMAKE_SOURCE_DIR}/host/app)
