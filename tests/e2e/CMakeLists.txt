# End to end: the real shadowbench binary in scripted runs, as a user or a script runs it.
add_executable(test_e2e_scripted_run scripted_run_test.cpp)
target_link_libraries(test_e2e_scripted_run PRIVATE sb_audio nlohmann_json::nlohmann_json GTest::gtest_main
                      PkgConfig::STB sb_warnings)
target_include_directories(test_e2e_scripted_run PRIVATE ${CMAKE_SOURCE_DIR}/tests)
get_property(shipped GLOBAL PROPERTY SB_SHIPPED_PLUGINS)
add_dependencies(test_e2e_scripted_run shadowbench ${shipped} hello_curve fixture_throwing fixture_wrong_major)
target_compile_definitions(test_e2e_scripted_run PRIVATE
  SB_BIN="$<TARGET_FILE:shadowbench>"
  SB_FIXTURE_DIR="${CMAKE_BINARY_DIR}/fixtures/abi"
  SB_ASSETS="${SB_ASSETS_DIR}"
  SB_EXAMPLE_PLUGIN_DIR="${CMAKE_BINARY_DIR}/docs/example_plugin")
# Several of these write real-time WAVs and check their timing: run them alone.
gtest_discover_tests(test_e2e_scripted_run PROPERTIES LABELS e2e RUN_SERIAL TRUE DISCOVERY_TIMEOUT 60)
# Failing safe: a disabled mode stops at once; crashes zero the device (fixture plugins
# misbehave on command; the simulated device's last_force_file outlives the host).
add_executable(test_e2e_fail_safe fail_safe_test.cpp)
target_link_libraries(test_e2e_fail_safe PRIVATE GTest::gtest_main nlohmann_json::nlohmann_json sb_warnings)
target_include_directories(test_e2e_fail_safe PRIVATE ${CMAKE_SOURCE_DIR}/devices/simulated)
add_dependencies(test_e2e_fail_safe shadowbench simulated flat_torus test_misbehave test_misbehave_sonifier
                 test_hostile_mode test_hostile_device)
target_compile_definitions(test_e2e_fail_safe PRIVATE
  SB_BIN="$<TARGET_FILE:shadowbench>"
  SB_FIXTURE_MODES_DIR="${CMAKE_BINARY_DIR}/fixtures/modes"
  SB_FIXTURE_SONIFIERS_DIR="${CMAKE_BINARY_DIR}/fixtures/sonifiers"
  SB_FIXTURE_DEVICES_DIR="${CMAKE_BINARY_DIR}/fixtures/devices")
gtest_discover_tests(test_e2e_fail_safe PROPERTIES LABELS e2e DISCOVERY_TIMEOUT 60)

# The WAV a run writes, read by Python's wave module (a strict reader: plain PCM only).
find_program(SB_PYTHON3 python3)
if(SB_PYTHON3)
  add_test(NAME e2e.wav_output_reads_with_python_wave
           COMMAND ${SB_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/wav_python_check.py $<TARGET_FILE:shadowbench>)
  set_tests_properties(e2e.wav_output_reads_with_python_wave PROPERTIES LABELS e2e RUN_SERIAL TRUE TIMEOUT 120)
else()
  message(STATUS "python3 not found: e2e.wav_output_reads_with_python_wave is not registered")
endif()

# SIGTERM during a load: the process ends at once with 143 (no sleeps: it waits for the
# host's first output line, then signals).
add_executable(test_e2e_stop_signals stop_signal_test.cpp)
target_link_libraries(test_e2e_stop_signals PRIVATE GTest::gtest_main sb_warnings)
add_dependencies(test_e2e_stop_signals shadowbench flat_torus)
target_compile_definitions(test_e2e_stop_signals PRIVATE
  SB_BIN="$<TARGET_FILE:shadowbench>"
  SB_FIXTURE_DIR="${CMAKE_BINARY_DIR}/fixtures/abi")
gtest_discover_tests(test_e2e_stop_signals TEST_PREFIX "e2e." PROPERTIES LABELS e2e)

# Edits in scripted runs: --step undo/redo, saved edited geometry, event item ids (the
# test_editor fixture mode edits on a fixed schedule).
add_executable(test_e2e_edit_steps edit_steps_test.cpp)
target_link_libraries(test_e2e_edit_steps PRIVATE GTest::gtest_main nlohmann_json::nlohmann_json sb_warnings)
add_dependencies(test_e2e_edit_steps shadowbench simulated flat_torus test_editor)
target_compile_definitions(test_e2e_edit_steps PRIVATE
  SB_BIN="$<TARGET_FILE:shadowbench>"
  SB_FIXTURE_MODES_DIR="${CMAKE_BINARY_DIR}/fixtures/modes")
gtest_discover_tests(test_e2e_edit_steps TEST_PREFIX "e2e." PROPERTIES LABELS e2e DISCOVERY_TIMEOUT 60)
