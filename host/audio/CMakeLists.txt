# sb_audio: the host's audio service (sb::IAudio) on OpenAL Soft, and a small WAV reader.
add_library(sb_audio STATIC
  audio_service.cpp
  wav_file.cpp
)
target_include_directories(sb_audio PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
# FindOpenAL (CMake >= 3.25) provides OpenAL::OpenAL; OpenAL is private to the host.
target_link_libraries(sb_audio PUBLIC sb_plugin_api PRIVATE sb_core sb_read_file OpenAL::OpenAL sb_warnings)
