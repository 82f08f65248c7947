cmake_minimum_required(VERSION 3.25)
project(shadowbench VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(SB_PLUGIN_OUTPUT_DIR ${CMAKE_BINARY_DIR}/plugins)
set(SB_PLUGIN_API_INCLUDE ${CMAKE_SOURCE_DIR}/plugin_api/include)
set(SB_ASSETS_DIR ${CMAKE_SOURCE_DIR}/assets)

option(SB_BUILD_TESTS "Build the tests" ON)
option(SB_BUILD_BENCH "Build the benchmarks" ON)

find_package(OpenGL REQUIRED)
find_package(glfw3 3.3 REQUIRED)
find_package(glm REQUIRED)
find_package(OpenMesh REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(OpenAL REQUIRED)
find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(IMGUI REQUIRED IMPORTED_TARGET imgui)
pkg_check_modules(HIDAPI REQUIRED IMPORTED_TARGET hidapi-hidraw)
pkg_check_modules(STB REQUIRED IMPORTED_TARGET stb)
# Lead/follow between stations (host/app/station_link.cpp): Debian's libmosquitto-dev.
pkg_check_modules(MOSQUITTO REQUIRED IMPORTED_TARGET libmosquitto)
# Regina's engine (Debian regina-normal-dev, GPL-2.0-or-later): knot codes, HOMFLY-PT,
# volumes, Reidemeister simplification, and the knot census it ships. It has no CMake or
# pkg-config file; regina-engine-config names these flags.
find_path(REGINA_INCLUDE_DIR regina-normal/link/link.h REQUIRED)
find_library(REGINA_LIBRARY regina-engine REQUIRED)
pkg_check_modules(LIBXML2 REQUIRED IMPORTED_TARGET libxml-2.0)
find_library(GMP_LIBRARY gmp REQUIRED)
find_library(GMPXX_LIBRARY gmpxx REQUIRED)
add_library(regina_engine INTERFACE)
target_include_directories(regina_engine SYSTEM INTERFACE ${REGINA_INCLUDE_DIR}/regina-normal)
target_link_libraries(regina_engine INTERFACE ${REGINA_LIBRARY} PkgConfig::LIBXML2 ${GMPXX_LIBRARY} ${GMP_LIBRARY})
set(SB_KNOT_CENSUS_RGA /usr/share/regina-normal/examples/knot-census.rga CACHE FILEPATH
    "Regina's knot census (Debian regina-normal), the source of the generated knot table")

# Warnings for host code: a target, not global flags.
add_library(sb_warnings INTERFACE)
target_compile_options(sb_warnings INTERFACE -Wall -Wextra -Wpedantic -Wnon-virtual-dtor)

# Hot code that the sanitised tests run millions of times is compiled optimised in debug
# builds too (still instrumented): set_source_files_properties(... COMPILE_OPTIONS
# "${SB_DEBUG_OPTIMISED}"). Line tables only there: the sanitisers' traces keep their files
# and lines, and full debug info at -O2 more than doubled such a file's compile time
# (physics/world.cpp: 96 s -> 41 s) while showing few of its locals anyway.
set(SB_DEBUG_OPTIMISED "$<$<CONFIG:Debug>:-O2>;$<$<CONFIG:Debug>:-g1>")

# gold links the sanitised test binaries (about a hundred, up to 190 MB of debug info each)
# in about a quarter less CPU than the default bfd: used where the toolchain has it.
include(CheckLinkerFlag)
check_linker_flag(CXX -fuse-ld=gold SB_HAVE_GOLD)
if(SB_HAVE_GOLD)
  add_link_options(-fuse-ld=gold)
endif()

include(plugin_api/ShadowbenchPlugin.cmake)

add_subdirectory(plugin_api)
add_subdirectory(host)
add_subdirectory(plugins)
add_subdirectory(devices)
add_subdirectory(tools)
add_subdirectory(docs)
if(SB_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(SB_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
include(cmake/ShadowbenchInstall.cmake)
