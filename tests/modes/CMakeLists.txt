# The sticky and rolling_manifold modes, driven through the ABI with scripted probes on
# real plugin geometry (tests/core/plugin_geometry.h) and the host's shadow query service.
set(SB_MODE_TEST_PLUGINS sticky rolling_manifold flat_torus spun_knot knot)
add_executable(test_modes
  sticky_test.cpp
  rolling_manifold_test.cpp
  ${CMAKE_SOURCE_DIR}/host/app/shadow_query_service.cpp)
target_include_directories(test_modes PRIVATE ${CMAKE_SOURCE_DIR}/host/app ${CMAKE_SOURCE_DIR}/plugins/modes/sticky
                           ${CMAKE_SOURCE_DIR}/tests/core)
target_include_directories(test_modes PRIVATE ${CMAKE_SOURCE_DIR}/plugins/modes/rolling_manifold)  # rolling_manifold: its state extension and math
target_link_libraries(test_modes PRIVATE sb_loader sb_core GTest::gtest_main sb_warnings)
target_compile_definitions(test_modes PRIVATE SB_TEST_PLUGIN_DIR="${SB_PLUGIN_OUTPUT_DIR}")
add_dependencies(test_modes ${SB_MODE_TEST_PLUGINS})
gtest_discover_tests(test_modes TEST_PREFIX "modes." PROPERTIES LABELS unit DISCOVERY_TIMEOUT 30)
# The shadow_edit mode's geometry driven directly: random drags with preserve_type on 5_2
# (named by the host's invariants) and preserve_embedding on the spun trefoil.
add_executable(test_modes_shadow_edit shadow_edit_test.cpp)
target_include_directories(test_modes_shadow_edit PRIVATE ${CMAKE_SOURCE_DIR}/tests/core)
target_link_libraries(test_modes_shadow_edit PRIVATE shadow_edit_core sb_knot_curves sb_loader sb_core GTest::gtest_main sb_warnings)
target_compile_definitions(test_modes_shadow_edit PRIVATE SB_TEST_PLUGIN_DIR="${SB_PLUGIN_OUTPUT_DIR}"
                           SB_KNOTS_TABLE="${CMAKE_SOURCE_DIR}/assets/knots/invariants.json")
add_dependencies(test_modes_shadow_edit spun_knot)
gtest_discover_tests(test_modes_shadow_edit TEST_PREFIX "modes." PROPERTIES LABELS unit DISCOVERY_TIMEOUT 30)
# The shadow_edit and sketch plugins in scripted runs: the simulated device on a path file,
# the servo loop in lockstep and the host's scene-editing service (scripted_mode_rig.h).
add_executable(test_modes_scripted shadow_edit_scripted_test.cpp sketch_scripted_test.cpp)
target_include_directories(test_modes_scripted PRIVATE ${CMAKE_SOURCE_DIR}/tests/core ${CMAKE_SOURCE_DIR}/tests/app
                           ${CMAKE_SOURCE_DIR}/host/app)
target_link_libraries(test_modes_scripted PRIVATE sb_app GTest::gtest_main sb_warnings)
target_compile_definitions(test_modes_scripted PRIVATE SB_TEST_PLUGIN_DIR="${SB_PLUGIN_OUTPUT_DIR}"
                           SB_KNOTS_TABLE="${CMAKE_SOURCE_DIR}/assets/knots/invariants.json"
                           SB_TEST_DATA="${CMAKE_SOURCE_DIR}/tests/data")
add_dependencies(test_modes_scripted shadow_edit sketch simulated knot)
gtest_discover_tests(test_modes_scripted TEST_PREFIX "modes." PROPERTIES LABELS unit DISCOVERY_TIMEOUT 30)
# The demonstrations of shadow editing in R^4 (thesis 6.2.3.1-6.2.3.3), each a scene of
# assets/scenes: scripted drags untie string4d's trefoil shadow, leave the spun trefoil
# knotted, and take the flat torus's shadow self-intersections away.
add_executable(test_modes_demonstrations demonstrations_test.cpp)
target_include_directories(test_modes_demonstrations PRIVATE ${CMAKE_SOURCE_DIR}/tests/core ${CMAKE_SOURCE_DIR}/tests/app
                           ${CMAKE_SOURCE_DIR}/host/app)
target_link_libraries(test_modes_demonstrations PRIVATE shadow_edit_core sb_app GTest::gtest_main sb_warnings)
target_compile_definitions(test_modes_demonstrations PRIVATE SB_TEST_PLUGIN_DIR="${SB_PLUGIN_OUTPUT_DIR}"
                           SB_KNOTS_TABLE="${CMAKE_SOURCE_DIR}/assets/knots/invariants.json"
                           SB_TEST_DATA="${CMAKE_SOURCE_DIR}/tests/data" SB_SCENES_DIR="${CMAKE_SOURCE_DIR}/assets/scenes")
add_dependencies(test_modes_demonstrations shadow_edit simulated string4d spun_knot flat_torus knot)
gtest_discover_tests(test_modes_demonstrations TEST_PREFIX "modes." PROPERTIES LABELS unit DISCOVERY_TIMEOUT 30)
