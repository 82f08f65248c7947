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
sb_add_core_test(partial_refit)  # shadow_index.cpp's partial refit against brute force
sb_add_core_test(surface_versions)  # recycled same-topology versions against brute force

# The shadow index on real plugin meshes (spun knot, flat torus, catalogue knot), built
# through the loader as the host builds them (plugin_geometry.h).
set(SB_CORE_TEST_PLUGINS flat_torus spun_knot knot)
add_executable(test_core_shadow_index shadow_index_test.cpp)
target_link_libraries(test_core_shadow_index PRIVATE sb_loader sb_core GTest::gtest_main sb_warnings)
target_compile_definitions(test_core_shadow_index PRIVATE SB_TEST_PLUGIN_DIR="${SB_PLUGIN_OUTPUT_DIR}")
add_dependencies(test_core_shadow_index ${SB_CORE_TEST_PLUGINS})
gtest_discover_tests(test_core_shadow_index TEST_PREFIX "core." PROPERTIES LABELS unit DISCOVERY_TIMEOUT 30)

# Exact proximity in any dimension, against dense sampling (and the R^4 triangle primitive).
sb_add_core_test(proximity)
# The bead relaxation model and its no-passage rule, on catalogue knots named by the
# host's invariants (knot_name.h).
sb_add_core_test(bead_relax)
target_link_libraries(test_core_bead_relax PRIVATE sb_knot_curves)
target_compile_definitions(test_core_bead_relax PRIVATE SB_KNOTS_TABLE="${CMAKE_SOURCE_DIR}/assets/knots/invariants.json")

# The broken surface diagram and its invariants on real plugin meshes (spun and twist-spun
# knots, the flat torus, the sphere).
add_executable(test_core_surface_diagram surface_diagram_test.cpp)
target_link_libraries(test_core_surface_diagram PRIVATE sb_loader sb_core GTest::gtest_main sb_warnings)
target_compile_definitions(test_core_surface_diagram PRIVATE SB_TEST_PLUGIN_DIR="${SB_PLUGIN_OUTPUT_DIR}")
add_dependencies(test_core_surface_diagram flat_torus spun_knot sphere)
gtest_discover_tests(test_core_surface_diagram TEST_PREFIX "core." PROPERTIES LABELS unit DISCOVERY_TIMEOUT 30)
# The shared Fox colouring solver against brute force.
add_executable(test_core_fox_colourings fox_colourings_test.cpp)
target_link_libraries(test_core_fox_colourings PRIVATE sb_core GTest::gtest_main sb_warnings)
gtest_discover_tests(test_core_fox_colourings TEST_PREFIX "core." PROPERTIES LABELS unit DISCOVERY_TIMEOUT 30)
# The 4D physical world (host/core/physics).
add_subdirectory(physics)
