sb_add_plugin(contact SOURCES contact.cpp)
target_link_libraries(contact PRIVATE sb_math)
