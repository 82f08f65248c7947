# Tests of host/render; ctest names start "render.". The e2e ones need a display
# (./test.sh runs ctest under xvfb-run) and skip with a message without one.
function(sb_add_render_test name)
  cmake_parse_arguments(arg "" "" "LABELS" ${ARGN})
  add_executable(test_render_${name} ${name}_test.cpp)
  target_link_libraries(test_render_${name} PRIVATE sb_render GTest::gtest_main sb_warnings)
  if(arg_LABELS)
    gtest_discover_tests(test_render_${name} TEST_PREFIX "render." DISCOVERY_TIMEOUT 30
                         PROPERTIES LABELS "${arg_LABELS}")
  else()
    gtest_discover_tests(test_render_${name} TEST_PREFIX "render." DISCOVERY_TIMEOUT 30)
  endif()
endfunction()

sb_add_render_test(view_controller)
sb_add_render_test(ui_panels)
sb_add_render_test(camera)
sb_add_render_test(renderer_e2e LABELS e2e)
# Issue 4 (visual modes): options parsing, tube frames, and every mode on the pixels.
sb_add_render_test(render_options)
sb_add_render_test(tube)
sb_add_render_test(render_modes_e2e LABELS e2e)
sb_add_render_test(progress)
