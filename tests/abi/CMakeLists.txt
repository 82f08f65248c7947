# Broken and unusual plugins for the loader tests, kept out of the shipped plugin folder.
set(SB_ABI_FIXTURE_DIR ${CMAKE_BINARY_DIR}/fixtures/abi)
foreach(fixture WRONG_MAJOR SHORT NULL_ID DUPLICATE NO_ENTRY ZERO_SIZE LONG FUTURE_MINOR DANGLING_NAME
                DANGLING_CREATE DATA_CREATE BAD_INSTANCE NULL_METHOD)
  string(TOLOWER "fixture_${fixture}" target)
  add_library(${target} MODULE fixtures/bad_descriptor.cpp)
  target_include_directories(${target} PRIVATE ${SB_PLUGIN_API_INCLUDE})
  target_compile_definitions(${target} PRIVATE FIXTURE_${fixture})
  set_target_properties(${target} PROPERTIES PREFIX "" CXX_VISIBILITY_PRESET hidden
                        LIBRARY_OUTPUT_DIRECTORY ${SB_ABI_FIXTURE_DIR})
  list(APPEND SB_ABI_FIXTURES ${target})
endforeach()
add_library(fixture_throwing MODULE fixtures/throwing_object.cpp)
target_include_directories(fixture_throwing PRIVATE ${SB_PLUGIN_API_INCLUDE})
set_target_properties(fixture_throwing PROPERTIES PREFIX "" CXX_VISIBILITY_PRESET hidden
                      LIBRARY_OUTPUT_DIRECTORY ${SB_ABI_FIXTURE_DIR})
# A text file with a .so name: the loader must say it is not a library.
file(WRITE ${SB_ABI_FIXTURE_DIR}/fixture_not_elf.so "This is not a shared library.\n")

# The docs example plugin compiled with clang++ and nothing but plugin_api/include,
# while the host is built with g++: the ABI must not depend on the compiler.
find_program(SB_CLANGXX NAMES clang++ clang++-14)
if(SB_CLANGXX)
  set(clang_plugin ${CMAKE_BINARY_DIR}/fixtures/clang/hello_curve_clang.so)
  add_custom_command(
    OUTPUT ${clang_plugin}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_BINARY_DIR}/fixtures/clang
    COMMAND ${SB_CLANGXX} -std=c++17 -shared -fPIC -fvisibility=hidden -fvisibility-inlines-hidden -O1 -Wall -Wextra
            -I${SB_PLUGIN_API_INCLUDE} ${CMAKE_SOURCE_DIR}/docs/example_plugin/hello_curve.cpp -o ${clang_plugin}
    DEPENDS ${CMAKE_SOURCE_DIR}/docs/example_plugin/hello_curve.cpp
    COMMENT "Building the example plugin with clang++")
  add_custom_target(fixture_clang_plugin ALL DEPENDS ${clang_plugin})
  set(SB_CLANG_PLUGIN ${clang_plugin})
else()
  message(WARNING "clang++ not found: the cross-compiler ABI test will be skipped")
  set(SB_CLANG_PLUGIN "")
endif()

get_property(shipped GLOBAL PROPERTY SB_SHIPPED_PLUGINS)
list(JOIN shipped "," shipped_csv)
add_executable(test_abi_loading plugin_loading_test.cpp)
target_link_libraries(test_abi_loading PRIVATE sb_loader GTest::gtest_main sb_warnings)
target_compile_definitions(test_abi_loading PRIVATE
  SB_TEST_PLUGIN_DIR="${SB_PLUGIN_OUTPUT_DIR}"
  SB_TEST_FIXTURE_DIR="${SB_ABI_FIXTURE_DIR}"
  SB_TEST_CLANG_PLUGIN="${SB_CLANG_PLUGIN}"
  SB_TEST_SHIPPED="${shipped_csv}")
add_dependencies(test_abi_loading ${SB_ABI_FIXTURES} fixture_throwing ${shipped})
if(SB_CLANGXX)
  add_dependencies(test_abi_loading fixture_clang_plugin)
endif()
gtest_discover_tests(test_abi_loading)

add_test(NAME abi.example_plugin_in_docs
         COMMAND ${CMAKE_COMMAND} -DDOC=${CMAKE_SOURCE_DIR}/docs/ABI.md
                 -DSRC=${CMAKE_SOURCE_DIR}/docs/example_plugin/hello_curve.cpp -P ${CMAKE_CURRENT_SOURCE_DIR}/example_in_docs.cmake)

# Plugins of each kind compiled against the frozen 1.0 headers, and one whose structs are
# longer than this host's: the ABI 1.1 host must load them and read only what it knows.
set(SB_COMPAT_DIR ${CMAKE_BINARY_DIR}/fixtures/abi_compat)
foreach(kind OBJECT MODE SONIFIER DEVICE FUTURE)
  string(TOLOWER "compat_${kind}" target)
  add_library(${target} MODULE fixtures/v1_0_plugins.cpp)
  if(kind STREQUAL "FUTURE")
    target_include_directories(${target} PRIVATE ${SB_PLUGIN_API_INCLUDE})
  else()
    target_include_directories(${target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/v1_0/include)
  endif()
  target_compile_definitions(${target} PRIVATE FIXTURE_${kind})
  target_compile_options(${target} PRIVATE -fno-gnu-unique)
  set_target_properties(${target} PROPERTIES PREFIX "" CXX_VISIBILITY_PRESET hidden
                        LIBRARY_OUTPUT_DIRECTORY ${SB_COMPAT_DIR})
  list(APPEND SB_COMPAT_FIXTURES ${target})
endforeach()
add_executable(test_abi_compat abi_compat_test.cpp)
target_link_libraries(test_abi_compat PRIVATE sb_loader sb_core GTest::gtest_main sb_warnings)
target_compile_definitions(test_abi_compat PRIVATE SB_TEST_COMPAT_DIR="${SB_COMPAT_DIR}")
add_dependencies(test_abi_compat ${SB_COMPAT_FIXTURES})
gtest_discover_tests(test_abi_compat)
