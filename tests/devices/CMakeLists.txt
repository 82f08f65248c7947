# Device driver tests: phantom against a fake libHD, the spacemouse report parser, the
# mouse's pseudo-haptic C/D ratio, the replay trace round trip, and the simulated device.
set(SB_DEVICES_DIR ${CMAKE_CURRENT_SOURCE_DIR}/../../devices)
set(SB_HAPTICS_TESTS_DIR ${CMAKE_CURRENT_SOURCE_DIR}/../haptics)

# The fake OpenHaptics library: libHD.so in its own folder, never on the loader path.
add_library(fake_hd SHARED fake_hd/fake_hd.cpp)
set_target_properties(fake_hd PROPERTIES OUTPUT_NAME HD
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fixtures/fake_hd)
target_link_libraries(fake_hd PRIVATE Threads::Threads)

add_executable(test_devices_phantom phantom_test.cpp)
target_include_directories(test_devices_phantom PRIVATE ${SB_HAPTICS_TESTS_DIR} ${SB_DEVICES_DIR}/simulated)
target_link_libraries(test_devices_phantom PRIVATE sb_haptics GTest::gtest_main ${CMAKE_DL_LIBS} sb_warnings)
target_compile_definitions(test_devices_phantom PRIVATE
  SB_TEST_PHANTOM_SO="$<TARGET_FILE:phantom>"
  SB_TEST_FAKE_HD_SO="$<TARGET_FILE:fake_hd>"
  SB_TEST_HUGE_FORCE_SO="$<TARGET_FILE:test_huge_force>"
  SB_TEST_SIMULATED_SO="$<TARGET_FILE:simulated>")
add_dependencies(test_devices_phantom phantom fake_hd test_huge_force simulated)
gtest_discover_tests(test_devices_phantom PROPERTIES LABELS unit)

add_executable(test_devices_replay replay_test.cpp)
target_include_directories(test_devices_replay PRIVATE ${SB_HAPTICS_TESTS_DIR} ${SB_DEVICES_DIR}/simulated
  ${SB_DEVICES_DIR}/replay)
target_link_libraries(test_devices_replay PRIVATE sb_haptics sb_read_file GTest::gtest_main ${CMAKE_DL_LIBS} sb_warnings)
target_compile_definitions(test_devices_replay PRIVATE
  SB_TEST_REPLAY_SO="$<TARGET_FILE:replay>"
  SB_TEST_SIMULATED_SO="$<TARGET_FILE:simulated>")
add_dependencies(test_devices_replay replay simulated)
gtest_discover_tests(test_devices_replay PROPERTIES LABELS unit)

add_executable(test_devices_spacemouse spacemouse_report_test.cpp ${SB_DEVICES_DIR}/spacemouse/spacemouse_report.cpp)
target_include_directories(test_devices_spacemouse PRIVATE ${SB_DEVICES_DIR}/spacemouse)
target_link_libraries(test_devices_spacemouse PRIVATE GTest::gtest_main sb_warnings)
add_dependencies(test_devices_spacemouse spacemouse)
gtest_discover_tests(test_devices_spacemouse PROPERTIES LABELS unit)

add_executable(test_devices_pseudo_haptics pseudo_haptics_test.cpp)
target_include_directories(test_devices_pseudo_haptics PRIVATE ${SB_HAPTICS_TESTS_DIR} ${SB_DEVICES_DIR}/simulated
  ${SB_DEVICES_DIR}/mouse)
target_link_libraries(test_devices_pseudo_haptics PRIVATE sb_haptics GTest::gtest_main ${CMAKE_DL_LIBS} sb_warnings)
target_compile_definitions(test_devices_pseudo_haptics PRIVATE
  SB_TEST_MOUSE_SO="$<TARGET_FILE:mouse>"
  SB_TEST_SIMULATED_SO="$<TARGET_FILE:simulated>")
add_dependencies(test_devices_pseudo_haptics mouse simulated)
gtest_discover_tests(test_devices_pseudo_haptics PROPERTIES LABELS unit)

add_executable(test_devices_simulated simulated_device_test.cpp)
target_include_directories(test_devices_simulated PRIVATE ${SB_HAPTICS_TESTS_DIR} ${SB_DEVICES_DIR}/simulated)
target_link_libraries(test_devices_simulated PRIVATE sb_haptics sb_read_file GTest::gtest_main ${CMAKE_DL_LIBS} sb_warnings)
target_compile_definitions(test_devices_simulated PRIVATE SB_TEST_SIMULATED_SO="$<TARGET_FILE:simulated>")
add_dependencies(test_devices_simulated simulated)
gtest_discover_tests(test_devices_simulated PROPERTIES LABELS unit)

# The simulated hand tracing the scene's object in a real scripted run (the binary).
add_executable(test_devices_simulated_trace_e2e simulated_trace_e2e_test.cpp)
target_link_libraries(test_devices_simulated_trace_e2e PRIVATE sb_audio nlohmann_json::nlohmann_json
                      GTest::gtest_main sb_warnings)
add_dependencies(test_devices_simulated_trace_e2e shadowbench simulated knot sticky crossing_words)
target_compile_definitions(test_devices_simulated_trace_e2e PRIVATE SB_BIN="$<TARGET_FILE:shadowbench>")
gtest_discover_tests(test_devices_simulated_trace_e2e PROPERTIES LABELS e2e RUN_SERIAL TRUE DISCOVERY_TIMEOUT 60)
