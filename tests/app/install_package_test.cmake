# cmake --install, then what a plugin author does with the installed package: four plugin
# folders from --new-plugin (one per kind) built in one configure with find_package +
# shadowbench_add_plugin, loaded by the installed host beside its installed plugins.
# Run as: cmake -DBUILD=<build dir> -DWORK=<scratch dir> -P install_package_test.cmake
if(NOT BUILD OR NOT WORK)
  message(FATAL_ERROR "needs -DBUILD and -DWORK")
endif()
file(REMOVE_RECURSE ${WORK})
file(MAKE_DIRECTORY ${WORK}/src)
set(prefix ${WORK}/prefix)

function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "failed (${rc}): ${ARGN}\n${out}\n${err}")
  endif()
  set(run_out "${out}" PARENT_SCOPE)
endfunction()

run(${CMAKE_COMMAND} --install ${BUILD} --prefix ${prefix})
foreach(f bin/shadowbench include/shadowbench/abi.h include/shadowbench/plugin.h
          lib/cmake/Shadowbench/ShadowbenchConfig.cmake lib/cmake/Shadowbench/ShadowbenchConfigVersion.cmake
          lib/shadowbench/plugins/flat_torus.so share/shadowbench/assets/profiles/default.json)
  if(NOT EXISTS ${prefix}/${f})
    message(FATAL_ERROR "cmake --install did not install ${f}")
  endif()
endforeach()

# One folder per kind, as an author would make them; a parent project builds them all in
# one configure (each folder's own CMakeLists also builds alone).
set(kinds object mode device sonifier)
set(top "cmake_minimum_required(VERSION 3.25)\nproject(authors LANGUAGES CXX)\n")
foreach(kind ${kinds})
  run(${prefix}/bin/shadowbench --new-plugin ${kind} my_${kind} --out-dir ${WORK}/src)
  if(NOT EXISTS ${WORK}/src/my_${kind}/CMakeLists.txt OR NOT EXISTS ${WORK}/src/my_${kind}/my_${kind}.cpp)
    message(FATAL_ERROR "--new-plugin ${kind} wrote no plugin folder")
  endif()
  string(APPEND top "add_subdirectory(my_${kind})\n")
endforeach()
file(WRITE ${WORK}/src/CMakeLists.txt "${top}")
# A second --new-plugin into an existing folder must refuse and leave it alone.
execute_process(COMMAND ${prefix}/bin/shadowbench --new-plugin object my_object --out-dir ${WORK}/src
                RESULT_VARIABLE rc OUTPUT_QUIET ERROR_QUIET)
if(rc EQUAL 0)
  message(FATAL_ERROR "--new-plugin overwrote an existing folder")
endif()

run(${CMAKE_COMMAND} -S ${WORK}/src -B ${WORK}/build -DCMAKE_PREFIX_PATH=${prefix} -DCMAKE_BUILD_TYPE=Release)
run(${CMAKE_COMMAND} --build ${WORK}/build -j2)

# The installed host loads them next to its own installed plugins (not the build tree's).
run(${prefix}/bin/shadowbench --plugin-dir ${WORK}/build/plugins --list-plugins --json)
string(JSON n LENGTH "${run_out}" plugins)
math(EXPR last "${n} - 1")
set(found "")
set(installed_seen FALSE)
foreach(i RANGE ${last})
  string(JSON id GET "${run_out}" plugins ${i} id)
  string(JSON state GET "${run_out}" plugins ${i} state)
  string(JSON file GET "${run_out}" plugins ${i} file)
  string(JSON kind GET "${run_out}" plugins ${i} kind)
  if(id STREQUAL "flat_torus" AND file MATCHES "^${prefix}/lib/shadowbench/plugins/")
    set(installed_seen TRUE)
  endif()
  if(id MATCHES "^my_")
    if(NOT state STREQUAL "loaded" OR NOT id STREQUAL "my_${kind}")
      message(FATAL_ERROR "${file}: ${state} as ${kind}")
    endif()
    list(APPEND found ${id})
  endif()
endforeach()
if(NOT installed_seen)
  message(FATAL_ERROR "the installed host did not load its installed plugins:\n${run_out}")
endif()
list(LENGTH found nfound)
if(NOT nfound EQUAL 4)
  message(FATAL_ERROR "expected my_object, my_mode, my_device, my_sonifier loaded; found: ${found}")
endif()
# Each template passes the validator.
foreach(kind ${kinds})
  run(${prefix}/bin/shadowbench --validate-plugin ${WORK}/build/plugins/my_${kind}.so --validate-tick-samples 200)
endforeach()
file(REMOVE_RECURSE ${WORK})
message(STATUS "install, find_package(Shadowbench), --new-plugin x4, load and validate: ok")
