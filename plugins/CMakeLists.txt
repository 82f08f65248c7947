add_subdirectory(shared)
# Folders, not sources, are discovered: a new plugin is one new folder (docs/ARCHITECTURE.md).
# One folder per plugin; each CMakeLists is one sb_add_plugin call.
foreach(kind objects modes sonifiers)
  file(GLOB plugin_dirs CONFIGURE_DEPENDS LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/${kind}/*)
  foreach(dir ${plugin_dirs})
    if(EXISTS ${dir}/CMakeLists.txt)
      add_subdirectory(${dir})
    endif()
  endforeach()
endforeach()
