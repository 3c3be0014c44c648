# spirl: the single command-line entry point; parses flags and calls into the libraries.
file(GLOB SPIRL_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_executable(spirl ${SPIRL_CLI_SOURCES})
target_link_libraries(spirl PRIVATE spirl_train spirl_collect spirl_actor spirl_learner spirl_replay spirl_common CLI11::CLI11)
# Commands that share their helpers' names with another command (render, signal handling).
set_source_files_properties(render_kitchen_command.cc train_command.cc run_command.cc skill_replay_command.cc skill_range_command.cc skill_oracle_command.cc PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
# The start-up CPU check runs before anything else and must itself run on any x86-64 CPU:
# compiled for baseline x86-64 (this -march comes after the build's), alone.
set_source_files_properties(cpu_guard.cc PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON
                            COMPILE_OPTIONS "-march=x86-64;-mtune=generic")
