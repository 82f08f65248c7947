# sb_add_plugin(<id> SOURCES <files...> [OUTPUT_DIR <dir>])
# Builds one plugin library <id>.so into the build's plugin folder, or into OUTPUT_DIR
# for test fixtures (which are then not shipped plugins). The plugin sees only
# plugin_api/include: it never links the host, GLFW, ImGui, OpenAL or OpenMesh.
#
# Out of the tree, include this file from a checkout and call sb_add_plugin; nothing else
# needs setting:
#   include(/path/to/shadowbench/plugin_api/ShadowbenchPlugin.cmake)
#   sb_add_plugin(my_knot SOURCES my_knot.cpp)   # -> <build>/plugins/my_knot.so
# SB_PLUGIN_API_INCLUDE (the ABI headers) defaults to the include folder beside this file,
# SB_PLUGIN_OUTPUT_DIR (the plugin folder) to <build>/plugins; set either first to change it.
if(NOT DEFINED SB_PLUGIN_API_INCLUDE)
  set(SB_PLUGIN_API_INCLUDE ${CMAKE_CURRENT_LIST_DIR}/include)
endif()
if(NOT DEFINED SB_PLUGIN_OUTPUT_DIR)
  set(SB_PLUGIN_OUTPUT_DIR ${CMAKE_BINARY_DIR}/plugins)
endif()

function(sb_add_plugin id)
  cmake_parse_arguments(ARG "" "OUTPUT_DIR" "SOURCES" ${ARGN})
  if(NOT ARG_OUTPUT_DIR)
    set(ARG_OUTPUT_DIR ${SB_PLUGIN_OUTPUT_DIR})
    set_property(GLOBAL APPEND PROPERTY SB_SHIPPED_PLUGINS ${id})
  endif()
  add_library(${id} MODULE ${ARG_SOURCES})
  target_include_directories(${id} PRIVATE "${SB_PLUGIN_API_INCLUDE}")
  target_compile_features(${id} PRIVATE cxx_std_17)
  target_compile_options(${id} PRIVATE -Wall -Wextra -Wpedantic -fno-gnu-unique)
  set_target_properties(${id} PROPERTIES
    PREFIX ""
    CXX_VISIBILITY_PRESET hidden
    VISIBILITY_INLINES_HIDDEN ON
    LIBRARY_OUTPUT_DIRECTORY "${ARG_OUTPUT_DIR}")
  # Catch undefined symbols at link time rather than at dlopen.
  target_link_options(${id} PRIVATE -Wl,--no-undefined)
endfunction()

# The installed package's name for sb_add_plugin (find_package(Shadowbench) provides it);
# the same arguments, the same flags.
function(shadowbench_add_plugin id)
  sb_add_plugin(${id} ${ARGN})
endfunction()
