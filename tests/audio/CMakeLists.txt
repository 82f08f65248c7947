# Audio service units, the WAV reader, and the depth_tone end-to-end test (real time, ~3 s).
add_executable(test_audio_wav_file wav_file_test.cpp)
target_link_libraries(test_audio_wav_file PRIVATE sb_audio GTest::gtest_main sb_warnings)
gtest_discover_tests(test_audio_wav_file PROPERTIES LABELS unit)

# Each test runs in its own process (gtest_discover_tests), which the WAV-output tests
# need: OpenAL Soft fixes its configuration at a process's first ALC call.
add_executable(test_audio_service audio_service_test.cpp)
target_link_libraries(test_audio_service PRIVATE sb_audio sb_core GTest::gtest_main sb_warnings)
gtest_discover_tests(test_audio_service PROPERTIES LABELS unit)

add_executable(test_audio_depth_tone_e2e depth_tone_e2e_test.cpp)
target_link_libraries(test_audio_depth_tone_e2e PRIVATE sb_audio GTest::gtest_main ${CMAKE_DL_LIBS} sb_warnings)
target_compile_definitions(test_audio_depth_tone_e2e PRIVATE SB_DEPTH_TONE_PATH="$<TARGET_FILE:depth_tone>")
add_dependencies(test_audio_depth_tone_e2e depth_tone)
add_test(NAME test_audio_depth_tone_e2e COMMAND test_audio_depth_tone_e2e)
# Real-time audio is timed: run alone, so a parallel test cannot starve the pacing.
set_tests_properties(test_audio_depth_tone_e2e PROPERTIES LABELS e2e TIMEOUT 60 RUN_SERIAL TRUE)
