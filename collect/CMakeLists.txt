# spirl_collect: offline data generation (scripted planners and controllers, parallel
# collectors writing datasets).
file(GLOB_RECURSE SPIRL_COLLECT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(spirl_collect STATIC ${SPIRL_COLLECT_SOURCES})
target_link_libraries(spirl_collect PUBLIC spirl_envs spirl_common)
