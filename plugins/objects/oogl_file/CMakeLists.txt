# The reader is its own library so the host and the tests can link it too (standard library
# and POSIX only, plus the shared file reader).
add_library(sb_oogl_reader STATIC oogl_reader.cpp)
target_include_directories(sb_oogl_reader PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(sb_oogl_reader PUBLIC sb_read_file)
target_compile_features(sb_oogl_reader PUBLIC cxx_std_17)
target_compile_options(sb_oogl_reader PRIVATE -Wall -Wextra -Wpedantic)
set_target_properties(sb_oogl_reader PROPERTIES POSITION_INDEPENDENT_CODE ON)

sb_add_plugin(oogl_file SOURCES oogl_file.cpp)
target_link_libraries(oogl_file PRIVATE sb_oogl_reader)
