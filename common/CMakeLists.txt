# spirl_common: numerical core, skill model networks, configs, logging, I/O helpers.
file(GLOB_RECURSE SPIRL_COMMON_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(spirl_common STATIC ${SPIRL_COMMON_SOURCES})
target_include_directories(spirl_common PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(spirl_common PUBLIC spirl_proto Eigen3::Eigen spdlog::spdlog cppzmq Threads::Threads)
# glibc's vector math (nn/box_muller.cc)
target_link_libraries(spirl_common PUBLIC mvec)
