# spirl_replay: the replay table and its parts, the replay server.
file(GLOB_RECURSE SPIRL_REPLAY_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(spirl_replay STATIC ${SPIRL_REPLAY_SOURCES})
target_link_libraries(spirl_replay PUBLIC spirl_common)
