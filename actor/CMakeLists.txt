# spirl_actor: the actor and evaluator daemons (vectorised skill rollouts, the replay writer,
# the parameter client).
file(GLOB_RECURSE SPIRL_ACTOR_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(spirl_actor STATIC ${SPIRL_ACTOR_SOURCES})
target_link_libraries(spirl_actor PUBLIC spirl_envs spirl_common)
