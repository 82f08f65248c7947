# cmake --install: the host, the shipped plugins, the ABI headers, the assets and a CMake
# package, so that an out-of-tree plugin's CMakeLists is
#   find_package(Shadowbench) + shadowbench_add_plugin(my_knot SOURCES my_knot.cpp)
# Layout under the prefix (the installed host finds its plugins and assets from bin/):
#   bin/shadowbench
#   lib/shadowbench/plugins/<id>.so
#   include/shadowbench/*.h
#   share/shadowbench/assets/
#   lib/cmake/Shadowbench/ShadowbenchConfig.cmake, ShadowbenchConfigVersion.cmake,
#                         ShadowbenchPlugin.cmake
include(CMakePackageConfigHelpers)

install(TARGETS shadowbench RUNTIME DESTINATION bin)
get_property(sb_shipped_plugins GLOBAL PROPERTY SB_SHIPPED_PLUGINS)
install(TARGETS ${sb_shipped_plugins} LIBRARY DESTINATION lib/shadowbench/plugins)
install(DIRECTORY ${CMAKE_SOURCE_DIR}/plugin_api/include/shadowbench DESTINATION include)
install(DIRECTORY ${CMAKE_SOURCE_DIR}/assets/ DESTINATION share/shadowbench/assets)

set(sb_package_dir lib/cmake/Shadowbench)
configure_package_config_file(${CMAKE_SOURCE_DIR}/plugin_api/ShadowbenchConfig.cmake.in
  ${CMAKE_BINARY_DIR}/package/ShadowbenchConfig.cmake
  INSTALL_DESTINATION ${sb_package_dir})
# Plugins built against 0.1 load in any 0.x host of the same ABI major; the ABI's own
# version checks (docs/ABI.md) are what the loader enforces.
write_basic_package_version_file(${CMAKE_BINARY_DIR}/package/ShadowbenchConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/package/ShadowbenchConfig.cmake
              ${CMAKE_BINARY_DIR}/package/ShadowbenchConfigVersion.cmake
              ${CMAKE_SOURCE_DIR}/plugin_api/ShadowbenchPlugin.cmake
        DESTINATION ${sb_package_dir})
