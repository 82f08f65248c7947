# The shadow_edit mode's geometry (edit_core) and its relaxation runs (relax_run), a static
# library the mode, the sketch mode and their tests link: drags with falloff, the
# preserve_type / preserve_embedding checks, relaxation as one undo step.
add_library(shadow_edit_core STATIC edit_core.cpp relax_run.cpp)
target_include_directories(shadow_edit_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${SB_PLUGIN_API_INCLUDE})
target_link_libraries(shadow_edit_core PUBLIC sb_bead_relax PRIVATE sb_warnings)
set_target_properties(shadow_edit_core PROPERTIES POSITION_INDEPENDENT_CODE ON CXX_VISIBILITY_PRESET hidden
                      VISIBILITY_INLINES_HIDDEN ON)

sb_add_plugin(shadow_edit SOURCES shadow_edit.cpp)
target_link_libraries(shadow_edit PRIVATE shadow_edit_core)
# The drag checks' pre-filters: optimised in debug builds too (see host/core).
set_source_files_properties(edit_core.cpp PROPERTIES COMPILE_OPTIONS "${SB_DEBUG_OPTIMISED}")
