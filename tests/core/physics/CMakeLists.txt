# Unit tests of host/core/physics; ctest names start "core.physics.".
function(sb_add_physics_test name)
  add_executable(test_core_physics_${name} ${name}_test.cpp)
  target_link_libraries(test_core_physics_${name} PRIVATE sb_physics GTest::gtest_main sb_warnings)
  gtest_discover_tests(test_core_physics_${name} TEST_PREFIX "core.physics." DISCOVERY_TIMEOUT 30)
endfunction()

sb_add_physics_test(world)          # energy, stable step, determinism, API checks
sb_add_physics_test(contact)        # lifting through a hooked sphere, cloth sliding off a ribbon
sb_add_physics_test(pair_cache)     # the kept pairs' certificates against brute force
sb_add_physics_test(body_bvh)       # the bodies' trees against brute force at random poses
sb_add_physics_test(kept_pairs)     # the kept lists of two bodies against brute force after motions
# Random drags against an independent brute-force 4D check: 30 simulated seconds, about
# 2.5 min of CPU under the sanitisers with the step and the checker at -O2 (labelled slow;
# a high COST starts it first on a fresh machine, which has no test timings yet).
add_executable(test_core_physics_no_penetration no_penetration_test.cpp)
target_link_libraries(test_core_physics_no_penetration PRIVATE sb_physics GTest::gtest_main sb_warnings)
gtest_discover_tests(test_core_physics_no_penetration TEST_PREFIX "core.physics." PROPERTIES LABELS slow TIMEOUT 1200
                     COST 1000 DISCOVERY_TIMEOUT 30)
# 30 simulated seconds with a brute-force pass after every step: optimised in debug builds
# too (still sanitised), so the test stays seconds, not minutes.
set_source_files_properties(no_penetration_test.cpp contact_test.cpp pair_cache_test.cpp body_bvh_test.cpp kept_pairs_test.cpp PROPERTIES COMPILE_OPTIONS "${SB_DEBUG_OPTIMISED}")
sb_add_physics_test(certificate)    # the pair cache's certificates at the edges of their arguments
set_source_files_properties(certificate_test.cpp PROPERTIES COMPILE_OPTIONS "${SB_DEBUG_OPTIMISED}")
