# spirl_bench: Google Benchmark binary; run with --benchmark_format=json.
file(GLOB SPIRL_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_executable(spirl_bench ${SPIRL_BENCH_SOURCES})
target_link_libraries(spirl_bench PRIVATE spirl_train spirl_collect spirl_actor spirl_learner spirl_replay spirl_common benchmark::benchmark)
# Benchmarks of each domain define their own RandomActions: one translation unit each.
set_target_properties(spirl_bench PROPERTIES UNITY_BUILD OFF)
