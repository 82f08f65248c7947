sb_add_plugin(sketch SOURCES sketch.cpp)
target_include_directories(sketch PRIVATE ${CMAKE_SOURCE_DIR}/devices/mouse)  # pseudo_haptics.h: the grid
target_link_libraries(sketch PRIVATE shadow_edit_core)
