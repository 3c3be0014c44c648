# One test binary per library folder; every *_test.cc under a folder joins its binary (tests
# mirror the sources: tests/actor/service/actor_daemon_test.cc tests actor/service/actor_daemon.cc),
# and its tests get the folder's name as their label. tests/cli holds the tests that drive the
# spirl binary's subcommands. Tests in a folder listed in
# SPIRL_SERIAL_TEST_FOLDERS run alone (RUN_SERIAL): they time round trips or sample memory
# under load.
set(SPIRL_SERIAL_TEST_FOLDERS stress)

# Tests that need their own treatment get the label <folder>-<tag> instead, chosen here by
# gtest filter ("filter=tag", the first matching entry wins), so .ci/run selects by label:
#   slow         trains a model end to end: the Release stage only
#   render       EGL software rendering (Mesa leaks in its driver: no leak checks)
#   concurrency  runs threads or talks across processes: the TSan stage runs these
#   timing       bounds that are timings, which sanitiser slowdowns break (not under TSan)
# An entry "filter=tag+name" also gives its tests the properties listed in
# SPIRL_TEST_PROPERTIES_<name> (set_tests_properties pairs, e.g. a ctest fixture).
#
# SacTrainerTest's dataset and pretrained models (~9 s) are made once per ctest run, not once
# per test process: SacTrainerModelsTest, the setup test of the fixture sac_trainer_models,
# writes them under the build tree, where the SacTrainerTest tests read them (run directly,
# without the variable, the suite makes its own).
set(SPIRL_SAC_TRAINER_MODELS_ENV
    "SPIRL_SAC_TRAINER_MODELS=${CMAKE_CURRENT_BINARY_DIR}/fixtures/sac_trainer_models")
set(SPIRL_TEST_PROPERTIES_sac_trainer_models_setup
    FIXTURES_SETUP sac_trainer_models ENVIRONMENT "${SPIRL_SAC_TRAINER_MODELS_ENV}")
set(SPIRL_TEST_PROPERTIES_sac_trainer_models
    FIXTURES_REQUIRED sac_trainer_models ENVIRONMENT "${SPIRL_SAC_TRAINER_MODELS_ENV}")
set(SPIRL_TAGGED_TESTS_train
    "SacTrainerModelsTest.*=slow+sac_trainer_models_setup"
    "SacTrainerTest.*=slow+sac_trainer_models")
set(SPIRL_TAGGED_TESTS_envs "BlockStackRenderTest.*:KitchenRender*=render")
set(SPIRL_TAGGED_TESTS_cli "KitchenRenderCommandTest.*=render")
set(SPIRL_TAGGED_TESTS_actor
    "ReplayWriterTest.SlowAcksFromALiveReplayDoNotCauseAReconnect:ReplayWriterTest.ReconnectsAndResendsWhenTheReplayStopsAnswering=timing"
    "ReplayWriterTest.*:ParameterClientTest.*:ActorDaemonTest.*:EvaluatorTest.*=concurrency")
set(SPIRL_TAGGED_TESTS_replay
    "ReplayServerTest.QueuedBytesStayWithinTheBudgetAndComeBackAfterTheBurst:ReplayServerTest.AnIdleSessionExpiresAndItsClientMustSayHelloAgain=timing"
    "TableThreadsTest.*:ReplayServerTest.*=concurrency")
set(SPIRL_TAGGED_TESTS_learner
    "ReplaySamplerTest.*:ParameterPublisherTest.*:LearnerDaemonTest.*:SacAgentTest.TwoThreadsGiveTheSameUpdatesBitForBit:PretrainerTest.TwoThreadsGiveTheSameRunBitForBitAndMayResumeWithOne=concurrency")
# (SideThread runs under TSan through the learner's two-thread tests, the SAC update's and
# pretraining's: CI's TSan stage builds the learner's tests, not common's.)
# The two integration tests left untagged check a flag and a bind policy, not concurrency,
# and spend ~18 s each training the test skill model (too slow under TSan).
set(SPIRL_TAGGED_TESTS_integration
    "LocalClusterTest.ARunDirectoryWithAPreviousRunIsRefusedWithoutResume:SecurityTest.BindingBeyondLoopbackWithoutCurveIsRefused=untagged"
    "*=concurrency")

function(spirl_test_binary name folder)
  file(GLOB_RECURSE sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/*_test.cc)
  if(NOT sources)
    return()
  endif()
  add_executable(${name} ${sources})
  target_link_libraries(${name} PRIVATE ${ARGN} GTest::gtest_main GTest::gmock)
  target_compile_definitions(${name} PRIVATE SPIRL_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                             SPIRL_BINARY="$<TARGET_FILE:spirl>")
  set(serial "")
  if(folder IN_LIST SPIRL_SERIAL_TEST_FOLDERS)
    set(serial RUN_SERIAL TRUE)
  endif()
  # Each tagged filter minus the earlier ones, then the rest, so every test is listed once.
  set(earlier "")
  foreach(entry IN LISTS SPIRL_TAGGED_TESTS_${folder})
    string(REGEX MATCH "^(.*)=([a-z]+)(\\+([a-z_]+))?$" matched "${entry}")
    if(NOT matched)
      message(FATAL_ERROR "SPIRL_TAGGED_TESTS_${folder}: \"${entry}\" is not filter=tag[+name]")
    endif()
    set(filter "${CMAKE_MATCH_1}")
    set(label "${folder}-${CMAKE_MATCH_2}")
    if(CMAKE_MATCH_2 STREQUAL "untagged")
      set(label "${folder}")
    endif()
    set(properties "")
    if(CMAKE_MATCH_4)
      set(properties ${SPIRL_TEST_PROPERTIES_${CMAKE_MATCH_4}})
      if(NOT properties)
        message(FATAL_ERROR "SPIRL_TAGGED_TESTS_${folder}: SPIRL_TEST_PROPERTIES_${CMAKE_MATCH_4} is empty")
      endif()
    endif()
    set(selected "${filter}")
    if(earlier)
      set(selected "${filter}-${earlier}")
      set(earlier "${earlier}:${filter}")
    else()
      set(earlier "${filter}")
    endif()
    gtest_discover_tests(${name} TEST_FILTER "${selected}" DISCOVERY_TIMEOUT 60 DISCOVERY_MODE PRE_TEST
                         PROPERTIES LABELS ${label} ${serial} ${properties})
  endforeach()
  if(earlier)
    gtest_discover_tests(${name} TEST_FILTER "-${earlier}" DISCOVERY_TIMEOUT 60 DISCOVERY_MODE PRE_TEST
                         PROPERTIES LABELS ${folder} ${serial})
  else()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 DISCOVERY_MODE PRE_TEST PROPERTIES LABELS ${folder} ${serial})
  endif()
endfunction()

# Test files whose file-local helpers share names with another test of their binary compile
# on their own rather than in a unity batch (see SPIRL_UNITY_BUILD).
set_source_files_properties(
  envs/env_factory_test.cc collect/kitchen_collector_test.cc cli/kitchen_collect_command_test.cc
  actor/service/actor_daemon_test.cc actor/service/replay_writer_test.cc replay/table/table_snapshot_test.cc
  replay/table/table_test.cc learner/service/parameter_publisher_test.cc envs/kitchen_env_factory_test.cc
  envs/env_spec_test.cc replay/table/table_threads_test.cc learner/service/replay_sampler_test.cc
  envs/kitchen_env_test.cc envs/kitchen_render_test.cc common/ops_gradient_test.cc
  learner/service/learner_daemon_test.cc
  PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)

spirl_test_binary(spirl_common_tests common spirl_common)
spirl_test_binary(spirl_env_spec_tests env_spec spirl_env_spec)
spirl_test_binary(spirl_envs_tests envs spirl_envs)
spirl_test_binary(spirl_collect_tests collect spirl_collect)
# spirl_replay: the n-step assembler is checked against the in-process trainer's TransitionRing.
spirl_test_binary(spirl_actor_tests actor spirl_actor spirl_replay)
spirl_test_binary(spirl_replay_tests replay spirl_replay)
spirl_test_binary(spirl_learner_tests learner spirl_learner)
spirl_test_binary(spirl_train_tests train spirl_train spirl_collect)
spirl_test_binary(spirl_cli_tests cli spirl_train spirl_collect spirl_actor)
spirl_test_binary(spirl_integration_tests integration spirl_train spirl_collect spirl_actor)
# Real replay processes under SIGKILL and hostile load, each test alone on the machine.
spirl_test_binary(spirl_stress_tests stress spirl_learner)

# ThreadSanitizer builds: a program with two real races through std::string::compare and a
# stream write, run with tests/tsan.supp; it passes only if TSan reports both, so the
# suppressions cannot hide races in the project's own string and stream code.
if(SPIRL_TSAN)
  add_executable(spirl_tsan_race_canary tsan/race_canary.cc)
  target_compile_options(spirl_tsan_race_canary PRIVATE -O0)
  target_link_libraries(spirl_tsan_race_canary PRIVATE Threads::Threads)
  add_test(NAME TsanSuppressionsKeepRealRacesTest COMMAND spirl_tsan_race_canary)
  set_tests_properties(TsanSuppressionsKeepRealRacesTest PROPERTIES
    LABELS tsan-concurrency
    ENVIRONMENT "TSAN_OPTIONS=suppressions=${PROJECT_SOURCE_DIR}/tests/tsan.supp exitcode=0 log_path=stderr"
    PASS_REGULAR_EXPRESSION "ThreadSanitizer: data race(.|\n)*ThreadSanitizer: data race")
endif()

# libFuzzer targets (-DSPIRL_FUZZ=ON with clang): tests/fuzz/*_fuzzer.cc, corpus in tests/fuzz/corpus.
if(SPIRL_FUZZ)
  file(GLOB fuzzers CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/*_fuzzer.cc)
  foreach(source ${fuzzers})
    get_filename_component(name ${source} NAME_WE)
    add_executable(spirl_${name} ${source})
    target_link_libraries(spirl_${name} PRIVATE spirl_replay)
    target_link_options(spirl_${name} PRIVATE -fsanitize=fuzzer)
  endforeach()
endif()

# Offline checks of deploy/ (Kubernetes manifests, compose file, Dockerfile): no cluster needed.
add_test(NAME DeployManifestsTest
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/deploy/check_manifests.py ${PROJECT_SOURCE_DIR}
                 $<TARGET_FILE:spirl>)
set_tests_properties(DeployManifestsTest PROPERTIES LABELS deploy)

# The Python client (clients/python/spirl_client.py) against real replay and learner
# processes; skipped (exit 77) when python3-zmq, python3-protobuf or protoc is missing.
add_test(NAME PythonClientTest
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/clients/python_client_test.py $<TARGET_FILE:spirl>
                 ${PROJECT_SOURCE_DIR})
set_tests_properties(PythonClientTest PROPERTIES LABELS "integration;python" SKIP_RETURN_CODE 77 TIMEOUT 180)

# Every library folder includes only from the folders below it (docs/architecture.md).
add_test(NAME LayoutTest COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/scripts/check_layout.py ${PROJECT_SOURCE_DIR})
set_tests_properties(LayoutTest PROPERTIES LABELS lint)

# Issue #19's bar per maze task from the shipped agents' published scores: its verdict rules
# on a made-up tree of agents (met, each way of failing, a missing seed).
add_test(NAME MazeFamilyBarTest COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/scripts/maze_family_bar.py --self-test)
set_tests_properties(MazeFamilyBarTest PROPERTIES LABELS results)

# The ranking diagnostic's ceiling (scripts/rank_ceiling.py) recovers the true spread and the
# noise of synthetic rank-candidates CSVs, and reads no spread where there is none.
add_test(NAME RankCeilingTest COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/scripts/rank_ceiling.py --self-test)
set_tests_properties(RankCeilingTest PROPERTIES LABELS results)

# A shipped agent (results/, docs/results.md) re-scored for a few episodes: the same episodes
# must come out as published (scripts/rescore_results.py --check; a third may differ by the
# machine's float rounding). One per method of each domain's headline table; block stacking's
# fixed-start deterministic episode flips with the instruction set for some agents (docs/results.md
# 4.00), so its checks are agents whose episode is the same tower under x86-64-v3 and -v4.
foreach(shipped block_stack/spirl_s0 block_stack/spirl-tempered-1m_s0 kitchen/spirl_s0 kitchen/spirl-n5_s1 kitchen/spirl-scaled_s1 kitchen/flat-prior_s0
                kitchen/sac_s1 kitchen/bc-sac_s1
                maze_demo/spirl_s0 maze_demo_rooms7/spirl_s0
                maze_demo_rooms7/spirl-n5_s0 maze_rooms304/spirl_s0 maze_rooms304/ssp_s0 maze_rooms304/ssp-entropy_s0
                maze_corridors405/spirl_s0 maze_rooms305/spirl_s0 maze_rooms306/spirl-n5_s1
                maze_corridors408/flat-prior_s0 maze_corridors409/spirl-n5_s1
                maze_corridors410/spirl-n5_s2 maze_rooms313/spirl-n5_s1)
  if(EXISTS ${PROJECT_SOURCE_DIR}/results/${shipped}/published.csv)
    string(REPLACE "/" "_" shipped_name ${shipped})
    add_test(NAME PublishedAgentRescoresTest.${shipped_name}
             COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/scripts/rescore_results.py
                     --check ${PROJECT_SOURCE_DIR}/results/${shipped} --episodes 3
                     --spirl $<TARGET_FILE:spirl>)
    set_tests_properties(PublishedAgentRescoresTest.${shipped_name} PROPERTIES LABELS results TIMEOUT 300)
  endif()
endforeach()
