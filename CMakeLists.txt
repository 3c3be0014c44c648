cmake_minimum_required(VERSION 3.25)
project(spirl VERSION 0.1.0 LANGUAGES CXX)

# Build configuration -------------------------------------------------------
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
# Binaries land in the build root: build/spirl, build/spirl_bench, build/spirl_*_tests.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

set(SPIRL_ARCH "auto" CACHE STRING
    "-march for every target: auto (x86-64-v4 where the build machine has AVX-512, else x86-64-v3), or a -march value: x86-64-v3, x86-64-v4, native")
option(SPIRL_NATIVE "Shorthand for -DSPIRL_ARCH=native" OFF)
option(SPIRL_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(SPIRL_TSAN "Build with ThreadSanitizer (cannot be combined with SPIRL_SANITIZE or SPIRL_FUZZ)" OFF)
option(SPIRL_FUZZ "Build the libFuzzer targets (clang; implies ASan + UBSan)" OFF)
option(SPIRL_BUILD_TESTS "Build the unit and integration tests" ON)
option(SPIRL_BUILD_BENCH "Build the spirl_bench benchmark binary" ON)
option(SPIRL_UNITY_BUILD "Compile each target's sources in batches (unity build): a full build costs ~3x less CPU" ON)

# A unity build compiles 8 sources per translation unit, so the heavy headers (Eigen,
# protobuf, gtest) are parsed and their templates instantiated once per batch instead of
# once per file (measured 3-3.7x less CPU for a library, docs/benchmarks.md "Build time").
# Names at namespace scope in one .cc, anonymous namespaces included, must therefore not
# clash with another .cc of the same target; -DSPIRL_UNITY_BUILD=OFF builds file by file.
if(SPIRL_UNITY_BUILD)
  set(CMAKE_UNITY_BUILD ON)
  set(CMAKE_UNITY_BUILD_BATCH_SIZE 8)
endif()

# The instruction set. A source build targets the machine it is built on by default: the
# AVX-512 level (x86-64-v4) where the build machine has it (the learner is ~1.3x faster,
# docs/benchmarks.md), else the portable AVX2 level (x86-64-v3). The container image pins
# x86-64-v3. A binary started on a CPU that lacks what it was built for stops with an error
# naming the missing extensions (cli/cpu_guard.cc), instead of dying of SIGILL.
if(SPIRL_NATIVE)
  set(SPIRL_MARCH native)
elseif(SPIRL_ARCH STREQUAL "auto")
  set(SPIRL_MARCH x86-64-v3)
  if(EXISTS /proc/cpuinfo)
    file(STRINGS /proc/cpuinfo spirl_cpu_flags REGEX "^flags" LIMIT_COUNT 1)
    set(spirl_has_v4 TRUE)
    foreach(feature avx512f avx512bw avx512cd avx512dq avx512vl)
      if(NOT spirl_cpu_flags MATCHES " ${feature}( |$)")
        set(spirl_has_v4 FALSE)
      endif()
    endforeach()
    if(spirl_has_v4)
      set(SPIRL_MARCH x86-64-v4)
    endif()
  endif()
else()
  set(SPIRL_MARCH ${SPIRL_ARCH})
endif()
message(STATUS "spirl: -march=${SPIRL_MARCH} (SPIRL_ARCH=${SPIRL_ARCH}, SPIRL_NATIVE=${SPIRL_NATIVE})")
add_compile_options(-march=${SPIRL_MARCH})
set(SPIRL_MARCH_RESOLVED ${SPIRL_MARCH} CACHE INTERNAL "The -march in use (read by bench/compare_with_pytorch.sh)")
set(CMAKE_CXX_FLAGS_RELEASE "-O3 -DNDEBUG")
set(CMAKE_CXX_FLAGS_RELWITHDEBINFO "-O3 -g -DNDEBUG")
add_compile_options(-Wall -Wextra -Wno-unused-parameter)
if(CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  # Lock annotations (common/sync/thread_annotations.h) are checked by clang, and a
  # violation fails the build (GCC ignores them; CI's TSan stage builds with clang).
  add_compile_options(-Wthread-safety -Werror=thread-safety)
endif()

# Sanitised builds carry line tables only (clang -gline-tables-only, GCC -g1; the last -g
# flag wins over the Debug type's -g): enough for the sanitizers' symbolised stack traces, and
# ~28 % less compile time than full debug info on the largest unity sources (docs/benchmarks.md).
set(SPIRL_SANITIZER_DEBUG_INFO $<IF:$<CXX_COMPILER_ID:Clang>,-gline-tables-only,-g1>)
if(SPIRL_FUZZ)
  add_compile_options(-O1 ${SPIRL_SANITIZER_DEBUG_INFO} -fsanitize=fuzzer-no-link,address,undefined
                      -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

if(SPIRL_SANITIZE)
  # -O1 keeps sanitised numerical tests fast enough; Debug builds keep Eigen's own asserts.
  add_compile_options(-O1 ${SPIRL_SANITIZER_DEBUG_INFO} -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

if(SPIRL_TSAN)
  if(SPIRL_SANITIZE OR SPIRL_FUZZ)
    message(FATAL_ERROR "SPIRL_TSAN cannot be combined with SPIRL_SANITIZE or SPIRL_FUZZ (TSan excludes ASan)")
  endif()
  # -O1 keeps the sanitised concurrency tests fast enough; libzmq is not instrumented, so
  # tests/tsan.supp names its frames (ctest runs pass it in TSAN_OPTIONS, see .ci/run).
  add_compile_options(-O1 ${SPIRL_SANITIZER_DEBUG_INFO} -fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
endif()

# Dependencies (all from Debian bookworm packages; see scripts/install-deps.sh)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Protobuf REQUIRED)
find_package(spdlog REQUIRED)
find_package(CLI11 REQUIRED)
find_package(cppzmq REQUIRED)
find_package(mujoco REQUIRED)
find_package(Threads REQUIRED)

# Libraries, one per folder; dependencies run one way:
# proto <- common <- env_spec <- envs <- {collect, actor}; common <- replay;
# {env_spec, replay} <- learner; {learner, envs} <- train; all <- cli
add_subdirectory(proto)
add_subdirectory(common)
add_subdirectory(env_spec)
add_subdirectory(envs)
add_subdirectory(collect)
add_subdirectory(replay)
add_subdirectory(learner)
add_subdirectory(train)
add_subdirectory(actor)
add_subdirectory(cli)

# The learner and the replay run without a simulator: fail the configure step if either
# reaches MuJoCo through its link line (they get environment specs from spirl_env_spec).
function(spirl_collect_links target out)
  set(seen ${${out}})
  get_target_property(links ${target} LINK_LIBRARIES)
  foreach(link IN LISTS links)
    if(TARGET ${link} AND NOT link IN_LIST seen)
      list(APPEND seen ${link})
      spirl_collect_links(${link} seen)
    endif()
  endforeach()
  set(${out} ${seen} PARENT_SCOPE)
endfunction()
foreach(target spirl_learner spirl_replay spirl_env_spec)
  set(links "")
  spirl_collect_links(${target} links)
  if("mujoco::mujoco" IN_LIST links)
    message(FATAL_ERROR "${target} links MuJoCo (through: ${links}); it must not")
  endif()
endforeach()

if(SPIRL_BUILD_TESTS)
  find_package(GTest REQUIRED)
  enable_testing()
  include(GoogleTest)
  add_subdirectory(tests)
endif()
if(SPIRL_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
