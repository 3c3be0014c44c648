# spirl_collect: offline data generation (scripted planners and controllers, parallel
# collectors writing datasets).
file(GLOB_RECURSE SPIRL_COLLECT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(spirl_collect STATIC ${SPIRL_COLLECT_SOURCES})
target_link_libraries(spirl_collect PUBLIC spirl_envs spirl_common)
# The domain collectors (and the kitchen policy) define file-local helpers under the names
# the others use (Chunk, RunChunk, EnvOptions, Gaussian): they compile on their own.
set_source_files_properties(kitchen/kitchen_collector.cc block_stack/block_stack_collector.cc
                            kitchen/kitchen_policy.cc
                            PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
