# Folders, not sources, are discovered: a new device is one new folder (docs/ARCHITECTURE.md).
# One folder per device driver; each builds one plugin library.
file(GLOB device_dirs CONFIGURE_DEPENDS LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(dir ${device_dirs})
  if(EXISTS ${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
