# The knot table (<build>/assets/knots/census.tsv) from Regina's knot census, made once
# per build tree and again only when the census, the braid list or the invariant code
# changes. No network: the census is Debian's regina-normal file.
#
# The generator compiles the invariant code itself, optimised and without sanitizers
# (60k knots take seconds so, minutes under ASan at -O0); the keys are the same because the
# code is the same.
add_executable(make_knot_census make_knot_census.cpp
  ${CMAKE_SOURCE_DIR}/host/core/knots/crossings.cpp
  ${CMAKE_SOURCE_DIR}/host/core/knots/invariants.cpp
  ${CMAKE_SOURCE_DIR}/host/core/so4.cpp
  ${CMAKE_SOURCE_DIR}/plugins/shared/knot_census.cpp)
target_include_directories(make_knot_census PRIVATE ${CMAKE_SOURCE_DIR}/host ${CMAKE_SOURCE_DIR}/plugins/shared)
target_compile_definitions(make_knot_census PRIVATE SB_GENERATED_ASSETS_DIR="${CMAKE_BINARY_DIR}/assets")
target_compile_options(make_knot_census PRIVATE -O2 -fno-sanitize=all)
target_link_options(make_knot_census PRIVATE -fno-sanitize=all)
target_link_libraries(make_knot_census PRIVATE sb_plugin_api glm::glm nlohmann_json::nlohmann_json sb_math regina_engine
                      Threads::Threads sb_warnings)
set(SB_KNOT_CENSUS_TSV ${CMAKE_BINARY_DIR}/assets/knots/census.tsv CACHE INTERNAL "")
add_custom_command(
  OUTPUT ${SB_KNOT_CENSUS_TSV}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_BINARY_DIR}/assets/knots
  COMMAND make_knot_census ${SB_KNOT_CENSUS_RGA} ${CMAKE_CURRENT_SOURCE_DIR}/rolfsen_braids.txt ${SB_KNOT_CENSUS_TSV}.tmp
  COMMAND ${CMAKE_COMMAND} -E rename ${SB_KNOT_CENSUS_TSV}.tmp ${SB_KNOT_CENSUS_TSV}
  DEPENDS make_knot_census ${SB_KNOT_CENSUS_RGA} ${CMAKE_CURRENT_SOURCE_DIR}/rolfsen_braids.txt
  COMMENT "Knot table from Regina's knot census"
  VERBATIM)
add_custom_target(knot_census_table ALL DEPENDS ${SB_KNOT_CENSUS_TSV})
