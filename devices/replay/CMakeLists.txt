sb_add_plugin(replay SOURCES replay.cpp trace.h)
target_link_libraries(replay PRIVATE sb_read_file)
