add_library(sb_core STATIC
  clifford_torus.cpp
  derived_data.cpp
  geometry_ops.cpp
  shadow_frame.cpp
  shadow_index.cpp
  sheet_crossings_worker.cpp
  so4.cpp
  surface_versions.cpp
  thread_role.cpp
  surface_intersections.cpp
  surface_diagram.cpp
  fox_colourings.cpp
  knots/crossings.cpp
  knots/invariants.cpp
  knots/naming.cpp
  knots/signature.cpp
  knots/diagram_drawing.cpp
  knots/colourings.cpp
  knots/curve_embedding.cpp
)
target_include_directories(sb_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(sb_core PUBLIC sb_plugin_api glm::glm OpenMeshCore Threads::Threads sb_bead_relax PRIVATE sb_math sb_warnings
  sb_knot_census sb_knot_builder regina_engine)

# Exact proximity in any dimension and the bead relaxation model: the standard library
# only, position-independent and hidden, so mode plugins link them statically as the host
# does (include as "core/proximity.h", "core/bead_relax.h").
add_library(sb_proximity STATIC proximity.cpp)
add_library(sb_bead_relax STATIC bead_relax.cpp)
target_link_libraries(sb_bead_relax PUBLIC sb_proximity)
foreach(t sb_proximity sb_bead_relax)
  target_include_directories(${t} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
  target_compile_features(${t} PUBLIC cxx_std_17)
  target_link_libraries(${t} PRIVATE sb_warnings)
  set_target_properties(${t} PROPERTIES POSITION_INDEPENDENT_CODE ON CXX_VISIBILITY_PRESET hidden
                        VISIBILITY_INLINES_HIDDEN ON)
endforeach()
add_subdirectory(export)

# The exact distance kernels run millions of times in the sanitised tests' random drags
# and relaxations: optimised in debug builds too (still instrumented), so those tests stay
# seconds, not minutes.
set_source_files_properties(proximity.cpp bead_relax.cpp surface_intersections.cpp PROPERTIES COMPILE_OPTIONS "${SB_DEBUG_OPTIMISED}")
# Likewise the knot analysis and invariants: the census tests name thousands of views.
set_source_files_properties(knots/crossings.cpp knots/invariants.cpp knots/signature.cpp fox_colourings.cpp knots/colourings.cpp PROPERTIES COMPILE_OPTIONS "${SB_DEBUG_OPTIMISED}")
add_subdirectory(physics)
