sb_add_plugin(simulated SOURCES simulated_device.cpp path_file.h)
target_link_libraries(simulated PRIVATE sb_read_file sb_math)
