sb_add_plugin(sticky SOURCES sticky.cpp)
target_link_libraries(sticky PRIVATE sb_math)
