# spirl_learner: skill-prior pretraining, prior-regularised SAC, the learner daemon. No
# MuJoCo: environment specs come from spirl_env_spec.
file(GLOB_RECURSE SPIRL_LEARNER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(spirl_learner STATIC ${SPIRL_LEARNER_SOURCES})
target_link_libraries(spirl_learner PUBLIC spirl_env_spec spirl_replay spirl_common)
