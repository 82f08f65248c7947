include(GoogleTest)
find_package(GTest REQUIRED)
# Each folder mirrors the source tree it tests.
foreach(dir fixtures core abi haptics audio render e2e formats fuzz objects surfaces devices sonifiers render_knots modes app)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
