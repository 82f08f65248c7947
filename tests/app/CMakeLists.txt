# host/app: the scene and profile readers, atomic saves, the report's JSON, scene items
# refused with the file and line.
add_executable(test_app_workshop_files workshop_files_test.cpp report_test.cpp)
target_link_libraries(test_app_workshop_files PRIVATE sb_app GTest::gtest_main sb_warnings)
target_compile_definitions(test_app_workshop_files PRIVATE SB_TEST_PLUGIN_DIR="${SB_PLUGIN_OUTPUT_DIR}")
get_property(shipped GLOBAL PROPERTY SB_SHIPPED_PLUGINS)
add_dependencies(test_app_workshop_files ${shipped})
gtest_discover_tests(test_app_workshop_files PROPERTIES LABELS unit)
# Unit tests of the host services in host/app, called as plugins call them (through the
# ABI interfaces), from the threads plugins call them from.
function(sb_add_app_test name)
  add_executable(test_app_${name} ${name}_test.cpp)
  target_link_libraries(test_app_${name} PRIVATE sb_app GTest::gtest_main Threads::Threads sb_warnings)
  gtest_discover_tests(test_app_${name} TEST_PREFIX "app." DISCOVERY_TIMEOUT 30)
endfunction()

sb_add_app_test(scene_service)
sb_add_app_test(cli)
sb_add_app_test(shadow_query_service)
# The application's parts: workshop files (profiles, scenes) and what the host does with them.
add_executable(test_app_workshop_files_force_cap workshop_files_force_cap_test.cpp)
target_link_libraries(test_app_workshop_files_force_cap PRIVATE sb_app GTest::gtest_main nlohmann_json::nlohmann_json sb_warnings)
add_dependencies(test_app_workshop_files_force_cap shadowbench simulated flat_torus)
target_compile_definitions(test_app_workshop_files_force_cap PRIVATE SB_BIN="$<TARGET_FILE:shadowbench>")
gtest_discover_tests(test_app_workshop_files_force_cap DISCOVERY_TIMEOUT 60)
# Tests of host/app: the scene model's loading cost and the stop signals.
add_executable(test_app_scene_model scene_model_test.cpp stop_signals_test.cpp autosave_test.cpp)
target_link_libraries(test_app_scene_model PRIVATE sb_app GTest::gtest_main sb_warnings)
target_compile_definitions(test_app_scene_model PRIVATE SB_TEST_PLUGIN_DIR="${SB_PLUGIN_OUTPUT_DIR}")
add_dependencies(test_app_scene_model flat_torus torus_knot)
gtest_discover_tests(test_app_scene_model TEST_PREFIX "app." PROPERTIES LABELS unit)
# The UI's command interface without a window: AppUi -> AppCommands -> session and scene.
add_executable(test_app_commands commands_test.cpp)
target_link_libraries(test_app_commands PRIVATE sb_app GTest::gtest_main sb_warnings)
target_compile_definitions(test_app_commands PRIVATE SB_TEST_PLUGIN_DIR="${SB_PLUGIN_OUTPUT_DIR}")
add_dependencies(test_app_commands flat_torus inspect simulated)
gtest_discover_tests(test_app_commands TEST_PREFIX "app." PROPERTIES LABELS unit)
# scene_info (--info, the UI's item summaries): derived facts computed once, from core::derived_data().
add_executable(test_app_scene_info scene_info_test.cpp)
target_link_libraries(test_app_scene_info PRIVATE sb_app GTest::gtest_main sb_warnings)
target_compile_definitions(test_app_scene_info PRIVATE SB_TEST_PLUGIN_DIR="${SB_PLUGIN_OUTPUT_DIR}"
  SB_KNOTS_TABLE="${CMAKE_SOURCE_DIR}/assets/knots/invariants.json")
add_dependencies(test_app_scene_info flat_torus torus_knot spun_knot knot)
gtest_discover_tests(test_app_scene_info TEST_PREFIX "app." PROPERTIES LABELS unit)
# The shadow query service on frames of real plugin geometry (plugin_geometry.h).
add_executable(test_app_shadow_query_frames shadow_query_frames_test.cpp)
target_include_directories(test_app_shadow_query_frames PRIVATE ${CMAKE_SOURCE_DIR}/tests/core)
target_link_libraries(test_app_shadow_query_frames PRIVATE sb_app GTest::gtest_main sb_warnings)
target_compile_definitions(test_app_shadow_query_frames PRIVATE SB_TEST_PLUGIN_DIR="${SB_PLUGIN_OUTPUT_DIR}")
add_dependencies(test_app_shadow_query_frames spun_knot knot)
gtest_discover_tests(test_app_shadow_query_frames TEST_PREFIX "app." PROPERTIES LABELS unit DISCOVERY_TIMEOUT 30)
# Workshops: profiles with stations, the chooser's list, session recordings, broker addresses.
add_executable(test_app_workshop_profiles workshop_profiles_test.cpp)
target_link_libraries(test_app_workshop_profiles PRIVATE sb_app GTest::gtest_main sb_warnings)
target_compile_definitions(test_app_workshop_profiles PRIVATE SB_ASSETS="${CMAKE_SOURCE_DIR}/assets")
gtest_discover_tests(test_app_workshop_profiles TEST_PREFIX "app." PROPERTIES LABELS unit)
# The workshop tools through the binary: profiles render, autosave after SIGKILL, record
# and replay, lead and follow through mosquitto.
add_executable(test_app_workshop_runs workshop_runs_test.cpp)
target_link_libraries(test_app_workshop_runs PRIVATE sb_app GTest::gtest_main sb_warnings)
target_compile_definitions(test_app_workshop_runs PRIVATE SB_ASSETS="${CMAKE_SOURCE_DIR}/assets" SB_BIN="$<TARGET_FILE:shadowbench>")
get_property(shipped GLOBAL PROPERTY SB_SHIPPED_PLUGINS)
add_dependencies(test_app_workshop_runs shadowbench ${shipped})
gtest_discover_tests(test_app_workshop_runs TEST_PREFIX "app." PROPERTIES LABELS e2e DISCOVERY_TIMEOUT 60)
# The plugin authors' tools (--describe, --list-plugins --json, --validate-plugin), run as
# a user runs them; the validator against every shipped plugin and each broken fixture.
add_executable(test_app_plugin_tools plugin_tools_test.cpp)
target_link_libraries(test_app_plugin_tools PRIVATE sb_loader nlohmann_json::nlohmann_json GTest::gtest_main sb_warnings)
get_property(shipped GLOBAL PROPERTY SB_SHIPPED_PLUGINS)
get_property(validator_fixtures GLOBAL PROPERTY SB_VALIDATOR_FIXTURES)
list(JOIN shipped "," shipped_csv)
target_compile_definitions(test_app_plugin_tools PRIVATE SB_BIN="$<TARGET_FILE:shadowbench>"
  SB_TEST_PLUGIN_DIR="${SB_PLUGIN_OUTPUT_DIR}" SB_TEST_SHIPPED="${shipped_csv}"
  SB_TEST_VALIDATOR_FIXTURES="${CMAKE_BINARY_DIR}/fixtures/validator"
  SB_TEST_MODE_FIXTURES="${CMAKE_BINARY_DIR}/fixtures/modes"
  SB_TEST_ABI_FIXTURES="${CMAKE_BINARY_DIR}/fixtures/abi" SB_TEST_DATA_DIR="${CMAKE_SOURCE_DIR}/tests/data")
add_dependencies(test_app_plugin_tools shadowbench ${shipped} ${validator_fixtures} test_sleeper)
gtest_discover_tests(test_app_plugin_tools TEST_PREFIX "app." DISCOVERY_TIMEOUT 30)
# --watch: a replaced plugin file reloaded in a session, instances recreated with their values.
add_executable(test_app_plugin_reload plugin_reload_test.cpp)
target_link_libraries(test_app_plugin_reload PRIVATE sb_app GTest::gtest_main sb_warnings)
get_property(watch_fixtures GLOBAL PROPERTY SB_WATCH_FIXTURES)
target_compile_definitions(test_app_plugin_reload PRIVATE SB_TEST_PLUGIN_DIR="${SB_PLUGIN_OUTPUT_DIR}"
  SB_WATCH_V1="${CMAKE_BINARY_DIR}/fixtures/watch/v1" SB_WATCH_V2="${CMAKE_BINARY_DIR}/fixtures/watch/v2")
add_dependencies(test_app_plugin_reload simulated ${watch_fixtures})
gtest_discover_tests(test_app_plugin_reload TEST_PREFIX "app." PROPERTIES LABELS unit)
# cmake --install and the CMake package: --new-plugin folders built out of tree and loaded.
add_test(NAME app.install_package_and_new_plugins
         COMMAND ${CMAKE_COMMAND} -DBUILD=${CMAKE_BINARY_DIR} -DWORK=${CMAKE_BINARY_DIR}/install_test
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/install_package_test.cmake)
set_tests_properties(app.install_package_and_new_plugins PROPERTIES TIMEOUT 300)
# The scene-editing service (sb.scene_edit.v1): checks, undo, the grab channel, refits.
add_executable(test_app_scene_edit_service scene_edit_service_test.cpp)
target_link_libraries(test_app_scene_edit_service PRIVATE sb_app GTest::gtest_main Threads::Threads sb_warnings)
target_compile_definitions(test_app_scene_edit_service PRIVATE SB_TEST_PLUGIN_DIR="${SB_PLUGIN_OUTPUT_DIR}")
add_dependencies(test_app_scene_edit_service flat_torus torus_knot)
gtest_discover_tests(test_app_scene_edit_service TEST_PREFIX "app." PROPERTIES LABELS unit DISCOVERY_TIMEOUT 30)
# The undo history: bit for bit over random mixes of edits, and what a step costs.
add_executable(test_app_undo_history undo_history_test.cpp)
target_link_libraries(test_app_undo_history PRIVATE sb_app GTest::gtest_main sb_warnings)
target_compile_definitions(test_app_undo_history PRIVATE SB_TEST_PLUGIN_DIR="${SB_PLUGIN_OUTPUT_DIR}")
add_dependencies(test_app_undo_history flat_torus torus_knot)
gtest_discover_tests(test_app_undo_history TEST_PREFIX "app." PROPERTIES LABELS unit DISCOVERY_TIMEOUT 30)
# Saved geometry (scene_parts): edited and sketched items reload bit for bit; malformed
# inline curves and 4OFF files are named with their line.
add_executable(test_app_scene_parts scene_parts_test.cpp)
target_link_libraries(test_app_scene_parts PRIVATE sb_app GTest::gtest_main sb_warnings)
target_compile_definitions(test_app_scene_parts PRIVATE SB_TEST_PLUGIN_DIR="${SB_PLUGIN_OUTPUT_DIR}")
add_dependencies(test_app_scene_parts flat_torus torus_knot)
gtest_discover_tests(test_app_scene_parts TEST_PREFIX "app." PROPERTIES LABELS unit DISCOVERY_TIMEOUT 30)
# The frame loop's upload plan after edits (positions of the moved part only).
add_executable(test_app_render_sync render_sync_test.cpp)
target_link_libraries(test_app_render_sync PRIVATE sb_app GTest::gtest_main sb_warnings)
target_compile_definitions(test_app_render_sync PRIVATE SB_TEST_PLUGIN_DIR="${SB_PLUGIN_OUTPUT_DIR}")
add_dependencies(test_app_render_sync flat_torus torus_knot)
gtest_discover_tests(test_app_render_sync TEST_PREFIX "app." PROPERTIES LABELS unit DISCOVERY_TIMEOUT 30)
# Derived facts (core::derived_data) follow edits and undo, computed once per geometry and view.
add_executable(test_app_derived_edits derived_edits_test.cpp)
target_link_libraries(test_app_derived_edits PRIVATE sb_app GTest::gtest_main sb_warnings)
target_compile_definitions(test_app_derived_edits PRIVATE SB_TEST_PLUGIN_DIR="${SB_PLUGIN_OUTPUT_DIR}")
add_dependencies(test_app_derived_edits torus_knot)
gtest_discover_tests(test_app_derived_edits TEST_PREFIX "app." PROPERTIES LABELS unit DISCOVERY_TIMEOUT 30)
# The colouring visual mode through the binary: its word on a surface it draws plain.
add_executable(test_app_colouring_run colouring_run_test.cpp)
target_link_libraries(test_app_colouring_run PRIVATE GTest::gtest_main sb_warnings)
target_compile_definitions(test_app_colouring_run PRIVATE SB_BIN="$<TARGET_FILE:shadowbench>")
add_dependencies(test_app_colouring_run shadowbench sphere spun_knot)
gtest_discover_tests(test_app_colouring_run TEST_PREFIX "app." PROPERTIES LABELS e2e DISCOVERY_TIMEOUT 30)

# The host's simulation (physics_runner.*): scene-file materials, lockstep, the hand's
# service; and the demonstration scenes lifted by the lift mode in scripted runs.
add_executable(test_app_physics physics_runner_test.cpp physics_scenes_test.cpp)
target_include_directories(test_app_physics PRIVATE ${CMAKE_SOURCE_DIR}/tests/modes ${CMAKE_SOURCE_DIR}/tests/app)
target_link_libraries(test_app_physics PRIVATE sb_app GTest::gtest_main sb_warnings)
target_compile_definitions(test_app_physics PRIVATE SB_TEST_PLUGIN_DIR="${SB_PLUGIN_OUTPUT_DIR}"
                           SB_ASSETS="${CMAKE_SOURCE_DIR}/assets")
add_dependencies(test_app_physics lift simulated chain ribbon cloth sphere)
gtest_discover_tests(test_app_physics TEST_PREFIX "app." PROPERTIES LABELS unit DISCOVERY_TIMEOUT 30)
# The scene's positions-only publish (move_parts, replace_part) against a fresh build.
sb_add_app_test(scene_model_positions)
