# Formats: the OOGL reader on real Geomview / MeshView files and on broken ones, the writers'
# round trips, and the oogl_file plugin through the ABI.
add_executable(test_formats oogl_reader_test.cpp export_test.cpp oogl_plugin_test.cpp)
target_link_libraries(test_formats PRIVATE sb_oogl_reader sb_export sb_loader GTest::gtest_main sb_warnings)
target_compile_definitions(test_formats PRIVATE
  SB_TEST_PLUGIN_DIR="${SB_PLUGIN_OUTPUT_DIR}"
  SB_TEST_GEOMVIEW_DIR="/usr/share/geomview/geom"
  SB_TEST_MESHVIEW_DIR="${CMAKE_SOURCE_DIR}/tests/data/meshview")
add_dependencies(test_formats oogl_file)
gtest_discover_tests(test_formats PROPERTIES LABELS unit)
