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

# The knot table generated from Regina's census (tools/knot_census): read by the `knot`
# plugin (names to DT codes) and the host (invariants to names).
add_library(sb_knot_census STATIC knot_census.cpp)
target_include_directories(sb_knot_census PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_features(sb_knot_census PUBLIC cxx_std_17)
target_compile_options(sb_knot_census PRIVATE -Wall -Wextra -Wpedantic)
target_compile_definitions(sb_knot_census PRIVATE SB_GENERATED_ASSETS_DIR="${CMAKE_BINARY_DIR}/assets")
set_target_properties(sb_knot_census PROPERTIES
  POSITION_INDEPENDENT_CODE ON
  CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON)

# A smooth curve in R^3 from a PD code (layout, relaxation, lifted over-strands): the
# `knot` and `link` plugins' census and typed-in knots.
add_library(sb_knot_builder STATIC knot_builder.cpp)
target_include_directories(sb_knot_builder PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_features(sb_knot_builder PUBLIC cxx_std_17)
target_link_libraries(sb_knot_builder PUBLIC sb_math)
target_compile_options(sb_knot_builder PRIVATE -Wall -Wextra -Wpedantic)
# Optimised in debug builds too (still instrumented): the census tests build thousands of knots.
# (and the 9.7 MB census table read once per test process).
set_source_files_properties(knot_builder.cpp knot_census.cpp PROPERTIES COMPILE_OPTIONS "${SB_DEBUG_OPTIMISED}")
set_target_properties(sb_knot_builder PROPERTIES
  POSITION_INDEPENDENT_CODE ON
  CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON)

# PD/DT/Gauss codes read by Regina's engine (Debian libregina-engine).
add_library(sb_knot_codes STATIC knot_codes.cpp)
target_include_directories(sb_knot_codes PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_features(sb_knot_codes PUBLIC cxx_std_17)
target_link_libraries(sb_knot_codes PUBLIC regina_engine)
target_compile_options(sb_knot_codes PRIVATE -Wall -Wextra -Wpedantic)
set_target_properties(sb_knot_codes PROPERTIES
  POSITION_INDEPENDENT_CODE ON
  CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON)
