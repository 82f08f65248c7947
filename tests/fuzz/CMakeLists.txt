# libFuzzer targets, one per file format the workbench reads (OOGL, scene, profile, device
# trace, simulated-hand path), built with clang++ directly (the project compiler is g++)
# like tests/abi builds its clang fixture. Each runs the real reader on text for a bounded
# time from its corpus (corpus/<format>/: real files and the hostile inputs, README).
find_program(SB_FUZZ_CLANGXX NAMES clang++-14 clang++)
set(SB_FUZZ_OK FALSE)
if(SB_FUZZ_CLANGXX)
  # Probe for the fuzzer runtime (Debian: libclang-rt-14-dev).
  set(probe_dir ${CMAKE_CURRENT_BINARY_DIR}/probe)
  file(MAKE_DIRECTORY ${probe_dir})
  file(WRITE ${probe_dir}/probe.cpp
       "#include <cstdint>\n#include <cstddef>\nextern \"C\" int LLVMFuzzerTestOneInput(const uint8_t*, size_t) { return 0; }\n")
  execute_process(COMMAND ${SB_FUZZ_CLANGXX} -fsanitize=fuzzer,address,undefined ${probe_dir}/probe.cpp -o ${probe_dir}/probe
                  RESULT_VARIABLE probe_rc OUTPUT_QUIET ERROR_QUIET)
  if(probe_rc EQUAL 0)
    set(SB_FUZZ_OK TRUE)
  endif()
endif()
if(NOT SB_FUZZ_OK)
  message(WARNING "clang++ with the libFuzzer runtime not found (install clang-14 and libclang-rt-14-dev): the fuzz tests are skipped")
  return()
endif()

# Seconds each target runs in ctest: the nine of them take about two minutes together.
set(SB_FUZZ_SECONDS 10 CACHE STRING "seconds each fuzz target runs in ctest")

# sb_add_fuzzer(<name> HARNESS <file> SOURCES <reader sources> INCLUDES <dirs> CORPUS <format>
#               [SYSTEM_INCLUDES <dirs whose warnings are not ours>] [DEFINES <NAME=VALUE>]
#               [LIBS <libraries to link>]
#               [DEPENDS <targets of sb_fuzz_objects whose objects are in SOURCES>])
function(sb_add_fuzzer name)
  cmake_parse_arguments(ARG "" "HARNESS;CORPUS;STD" "SOURCES;INCLUDES;SYSTEM_INCLUDES;DEFINES;LIBS;DEPENDS" ${ARGN})
  if(NOT ARG_STD)
    set(ARG_STD c++17)
  endif()
  set(fuzzer ${CMAKE_CURRENT_BINARY_DIR}/${name}_fuzzer)
  set(includes)
  foreach(dir ${ARG_INCLUDES})
    list(APPEND includes -I${dir})
  endforeach()
  foreach(dir ${ARG_SYSTEM_INCLUDES})
    list(APPEND includes -isystem ${dir})
  endforeach()
  foreach(def ${ARG_DEFINES})
    list(APPEND includes -D${def})
  endforeach()
  add_custom_command(
    OUTPUT ${fuzzer}
    COMMAND ${SB_FUZZ_CLANGXX} -std=${ARG_STD} -g -O1 -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all
            -Wall -Wextra ${includes} ${CMAKE_CURRENT_SOURCE_DIR}/${ARG_HARNESS} ${ARG_SOURCES} ${ARG_LIBS} -o ${fuzzer}
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${ARG_HARNESS} ${ARG_SOURCES}
    IMPLICIT_DEPENDS CXX ${CMAKE_CURRENT_SOURCE_DIR}/${ARG_HARNESS}
    COMMENT "Building the ${name} fuzzer with clang++"
    VERBATIM)
  add_custom_target(${name}_fuzzer ALL DEPENDS ${fuzzer})
  if(ARG_DEPENDS)
    add_dependencies(${name}_fuzzer ${ARG_DEPENDS})
  endif()
  # A scratch corpus copy: libFuzzer writes new inputs into the first corpus folder.
  add_test(NAME fuzz.${name}
           COMMAND ${CMAKE_COMMAND} -E env ASAN_OPTIONS=detect_leaks=1:abort_on_error=0
                   LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan_suppressions.txt
                   UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1
                   sh -c "rm -rf work_${name} && mkdir -p work_${name} && ${fuzzer} -max_total_time=${SB_FUZZ_SECONDS} -timeout=10 -rss_limit_mb=1024 -max_len=4096 -print_final_stats=1 work_${name} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${ARG_CORPUS}"
           WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(fuzz.${name} PROPERTIES LABELS "fuzz" TIMEOUT 120)
endfunction()

# sb_fuzz_objects(<target> STD <std> SOURCES <files> INCLUDES <dirs>): sources that several
# fuzzers share, each compiled once (and again only when it changes) by the custom target
# <target>; the object files are in <target>_OBJECTS for sb_add_fuzzer's SOURCES, and
# DEPENDS <target> orders the fuzzers after them.
function(sb_fuzz_objects target)
  cmake_parse_arguments(ARG "" "STD" "SOURCES;INCLUDES" ${ARGN})
  set(includes)
  foreach(dir ${ARG_INCLUDES})
    list(APPEND includes -I${dir})
  endforeach()
  set(objects)
  foreach(src ${ARG_SOURCES})
    file(RELATIVE_PATH rel ${CMAKE_SOURCE_DIR} ${src})
    string(MAKE_C_IDENTIFIER ${rel} id)
    set(obj ${CMAKE_CURRENT_BINARY_DIR}/${target}/${id}.o)
    add_custom_command(
      OUTPUT ${obj}
      COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_CURRENT_BINARY_DIR}/${target}
      COMMAND ${SB_FUZZ_CLANGXX} -std=${ARG_STD} -g -O1 -fsanitize=fuzzer-no-link,address,undefined
              -fno-sanitize-recover=all -Wall -Wextra ${includes} -c ${src} -o ${obj}
      DEPENDS ${src}
      IMPLICIT_DEPENDS CXX ${src}
      COMMENT "Compiling ${rel} for the fuzzers with clang++"
      VERBATIM)
    list(APPEND objects ${obj})
  endforeach()
  add_custom_target(${target} DEPENDS ${objects})
  set(${target}_OBJECTS ${objects} PARENT_SCOPE)
endfunction()

set(shared_dir ${CMAKE_SOURCE_DIR}/plugins/shared)
set(oogl_dir ${CMAKE_SOURCE_DIR}/plugins/objects/oogl_file)
sb_add_fuzzer(oogl_reader HARNESS oogl_reader_fuzz.cpp CORPUS oogl
              SOURCES ${oogl_dir}/oogl_reader.cpp INCLUDES ${oogl_dir} ${shared_dir})
sb_add_fuzzer(trace HARNESS trace_fuzz.cpp CORPUS trace
              INCLUDES ${CMAKE_SOURCE_DIR}/devices/replay ${shared_dir} ${SB_PLUGIN_API_INCLUDE})
sb_add_fuzzer(path_file HARNESS path_fuzz.cpp CORPUS path
              INCLUDES ${CMAKE_SOURCE_DIR}/devices/simulated ${shared_dir})
# The scene and profile readers as the host runs them, without the application.
set(workshop_sources ${CMAKE_SOURCE_DIR}/host/app/workshop_files.cpp ${CMAKE_SOURCE_DIR}/host/render/render_options.cpp
    ${CMAKE_SOURCE_DIR}/host/core/export/atomic_file.cpp ${CMAKE_SOURCE_DIR}/host/core/so4.cpp
    ${CMAKE_SOURCE_DIR}/host/core/physics/materials.cpp)
set(workshop_includes ${CMAKE_SOURCE_DIR}/host/app ${CMAKE_SOURCE_DIR}/host ${CMAKE_SOURCE_DIR}/host/core ${shared_dir}
    ${SB_PLUGIN_API_INCLUDE})
# Compiled once for the scene, profile and session fuzzers.
sb_fuzz_objects(fuzz_workshop_objects STD c++20 SOURCES ${workshop_sources} INCLUDES ${workshop_includes})
sb_add_fuzzer(scene HARNESS scene_fuzz.cpp CORPUS scene STD c++20 SOURCES ${fuzz_workshop_objects_OBJECTS}
              INCLUDES ${workshop_includes} DEPENDS fuzz_workshop_objects)
sb_add_fuzzer(profile HARNESS profile_fuzz.cpp CORPUS profile STD c++20 SOURCES ${fuzz_workshop_objects_OBJECTS}
              INCLUDES ${workshop_includes} DEPENDS fuzz_workshop_objects)
# Knot and link codes as `knot:code=` and `link:code=` take them (Regina's reader, then the
# curve built from its diagram), and knot names as `knot:name=` looks them up in the census.
sb_add_fuzzer(knot_code HARNESS knot_code_fuzz.cpp CORPUS knot_code
              SOURCES ${shared_dir}/knot_codes.cpp ${shared_dir}/knot_builder.cpp ${shared_dir}/knot_census.cpp
              INCLUDES ${shared_dir} SYSTEM_INCLUDES ${REGINA_INCLUDE_DIR}/regina-normal
              DEFINES SB_KNOT_CENSUS="${SB_KNOT_CENSUS_TSV}" SB_GENERATED_ASSETS_DIR="${CMAKE_BINARY_DIR}/assets"
              LIBS ${REGINA_LIBRARY} ${LIBXML2_LINK_LIBRARIES} ${GMPXX_LIBRARY} ${GMP_LIBRARY}
              DEPENDS knot_census_table)
# Session recordings as `--replay-session` reads them (the header's scene by the scene reader).
sb_add_fuzzer(session HARNESS session_fuzz.cpp CORPUS session STD c++20
              SOURCES ${fuzz_workshop_objects_OBJECTS} ${CMAKE_SOURCE_DIR}/host/app/session_recording.cpp
              INCLUDES ${workshop_includes} DEPENDS fuzz_workshop_objects)
# The command line and the text it and scene items take: views, plugin choices, render options.
sb_add_fuzzer(cli HARNESS cli_fuzz.cpp CORPUS cli STD c++20
              SOURCES ${CMAKE_SOURCE_DIR}/host/app/cli.cpp ${CMAKE_SOURCE_DIR}/host/core/so4.cpp
                      ${CMAKE_SOURCE_DIR}/host/render/render_options.cpp
              INCLUDES ${CMAKE_SOURCE_DIR}/host/app ${CMAKE_SOURCE_DIR}/host ${shared_dir} ${SB_PLUGIN_API_INCLUDE})
# WAV sounds as IAudio::load_sound reads them.
sb_add_fuzzer(wav HARNESS wav_fuzz.cpp CORPUS wav
              SOURCES ${CMAKE_SOURCE_DIR}/host/audio/wav_file.cpp INCLUDES ${CMAKE_SOURCE_DIR}/host/audio ${shared_dir})
