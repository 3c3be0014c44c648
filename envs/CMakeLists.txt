# spirl_envs: the MuJoCo environments (maze, block stacking, kitchen), env batches, the
# episode score, rendering and pictures.
file(GLOB_RECURSE SPIRL_ENVS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(spirl_envs STATIC ${SPIRL_ENVS_SOURCES})
target_link_libraries(spirl_envs PUBLIC spirl_env_spec spirl_common mujoco::mujoco)
