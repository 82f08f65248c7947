# The shadow_edit mode's geometry (edit_core), a static library the mode and its tests
# link: drags with falloff and the preserve_type / preserve_embedding checks.
add_library(shadow_edit_core STATIC edit_core.cpp)
target_include_directories(shadow_edit_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(shadow_edit_core PUBLIC sb_bead_relax PRIVATE sb_warnings)
set_target_properties(shadow_edit_core PROPERTIES POSITION_INDEPENDENT_CODE ON CXX_VISIBILITY_PRESET hidden
                      VISIBILITY_INLINES_HIDDEN ON)
