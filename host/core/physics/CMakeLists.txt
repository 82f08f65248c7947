# The 4D physical world (rigid bodies, cloth, collision avoidance): plain C++20 + GLM on
# sb_core's geometry and exact proximity. Include as "core/physics/world.h".
add_library(sb_physics STATIC materials.cpp world.cpp pair_cache.cpp body_bvh.cpp)
target_include_directories(sb_physics PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/../..)
target_link_libraries(sb_physics PUBLIC sb_core glm::glm PRIVATE sb_proximity sb_warnings)
# The step runs tens of thousands of times in the sanitised tests: optimised in debug
# builds too (still instrumented), as proximity.cpp is.
set_source_files_properties(world.cpp pair_cache.cpp body_bvh.cpp PROPERTIES COMPILE_OPTIONS "${SB_DEBUG_OPTIMISED}")
