# Code shared by several plugins, linked statically into each so a plugin .so stays
# self-contained. Like a plugin it sees only plugin_api/include and the standard library.
add_library(sb_knot_curves STATIC knot_curves.cpp)
target_include_directories(sb_knot_curves PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${SB_PLUGIN_API_INCLUDE})
target_compile_features(sb_knot_curves PUBLIC cxx_std_17)
target_link_libraries(sb_knot_curves PUBLIC sb_math)
target_compile_options(sb_knot_curves PRIVATE -Wall -Wextra -Wpedantic)
set_target_properties(sb_knot_curves PROPERTIES
  POSITION_INDEPENDENT_CODE ON
  CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON)

# Parametric grid meshes with welded seams (header only), for the surface plugins.
add_library(sb_surface_grid INTERFACE)
target_include_directories(sb_surface_grid INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(sb_surface_grid INTERFACE sb_math)

# Reading a whole input file with a size limit, refusing directories, FIFOs and devices
# (header only): the replay, simulated and oogl_file plugins and the host share it.
add_library(sb_read_file INTERFACE)
target_include_directories(sb_read_file INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})

# Constants and small geometry (header only) shared by plugins and, where both need the
# same computation, by the host: sb_math.h (PI, TAU), closest_point.h.
add_library(sb_math INTERFACE)
target_include_directories(sb_math INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
