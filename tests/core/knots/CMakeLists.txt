# Tests of host/core/knots: crossing analysis, Gauss/PD codes, Jones/Alexander, identify.
add_executable(test_core_knots knots_test.cpp)
target_link_libraries(test_core_knots PRIVATE sb_core GTest::gtest_main Threads::Threads sb_warnings)
target_compile_definitions(test_core_knots PRIVATE
  SB_KNOTS_REFERENCE="${CMAKE_SOURCE_DIR}/tests/data/knots/reference.json"
  SB_KNOTS_TABLE="${CMAKE_SOURCE_DIR}/assets/knots/invariants.json"
  SB_KNOTS_CODES_OUT="${CMAKE_CURRENT_BINARY_DIR}/knot_codes.txt")
gtest_discover_tests(test_core_knots TEST_PREFIX "core." DISCOVERY_TIMEOUT 30 PROPERTIES LABELS unit)

# Regina round trip of the codes test_core_knots writes (skipped when regina is missing).
find_program(SB_REGINA_PYTHON regina-python)
add_test(NAME core.knots.regina_round_trip
  COMMAND sh -c "if [ -n \"$0\" ] && [ -x \"$0\" ]; then py=\"$0\"; elif python3 -c 'import regina' 2>/dev/null; then py=python3; else echo 'regina not importable: skipped'; exit 77; fi; \"$<TARGET_FILE:test_core_knots>\" --gtest_filter='codes.*' >/dev/null && \"$py\" \"$1\" check \"$2\""
          "${SB_REGINA_PYTHON}" "${CMAKE_CURRENT_SOURCE_DIR}/regina_tools.py" "${CMAKE_CURRENT_BINARY_DIR}/knot_codes.txt")
set_tests_properties(core.knots.regina_round_trip PROPERTIES SKIP_RETURN_CODE 77 LABELS unit)

# The census built, analysed in random views and named; codes typed in (Regina reads them).
add_executable(test_core_knot_census census_test.cpp)
target_link_libraries(test_core_knot_census PRIVATE sb_core sb_knot_census sb_knot_builder sb_knot_codes sb_knot_curves
                      GTest::gtest_main Threads::Threads sb_warnings)
target_compile_definitions(test_core_knot_census PRIVATE SB_KNOT_CENSUS="${SB_KNOT_CENSUS_TSV}")
add_dependencies(test_core_knot_census knot_census_table)
gtest_discover_tests(test_core_knot_census TEST_PREFIX "core." DISCOVERY_TIMEOUT 30 PROPERTIES LABELS unit)

# Signature: exact matrix signature against eigenvalues; known values in random views.
add_executable(test_core_knot_signature signature_test.cpp)
target_link_libraries(test_core_knot_signature PRIVATE sb_core GTest::gtest_main Threads::Threads sb_warnings)
gtest_discover_tests(test_core_knot_signature TEST_PREFIX "core." DISCOVERY_TIMEOUT 30 PROPERTIES LABELS unit)

# Fox colourings of knot and link diagrams: known counts, the colouring on the curve's
# segments, census knots in random views against Regina's determinant.
add_executable(test_core_knot_colourings colourings_test.cpp)
target_link_libraries(test_core_knot_colourings PRIVATE sb_core sb_knot_census sb_knot_builder sb_knot_codes sb_knot_curves
                      GTest::gtest_main Threads::Threads sb_warnings)
target_compile_definitions(test_core_knot_colourings PRIVATE SB_KNOT_CENSUS="${SB_KNOT_CENSUS_TSV}")
add_dependencies(test_core_knot_colourings knot_census_table)
gtest_discover_tests(test_core_knot_colourings TEST_PREFIX "core." DISCOVERY_TIMEOUT 30 PROPERTIES LABELS unit)
