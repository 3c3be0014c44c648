# spirl_env_spec: what an environment is without a simulator (options and their configs, task
# definitions, MJCF model texts, layouts, observation and action specs). No MuJoCo.
file(GLOB_RECURSE SPIRL_ENV_SPEC_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(spirl_env_spec STATIC ${SPIRL_ENV_SPEC_SOURCES})
target_link_libraries(spirl_env_spec PUBLIC spirl_common)
