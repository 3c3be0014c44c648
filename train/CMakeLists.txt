# spirl_train: the in-process trainer (`spirl train`) and prior rollouts: learners driving
# environments in one process.
file(GLOB_RECURSE SPIRL_TRAIN_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(spirl_train STATIC ${SPIRL_TRAIN_SOURCES})
target_link_libraries(spirl_train PUBLIC spirl_learner spirl_envs spirl_common)
