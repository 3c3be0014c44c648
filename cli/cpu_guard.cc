// The start-up check that this CPU has every x86 extension the binary was compiled for
// (cli/cpu_features.h). It runs before any other code of the binary (a constructor of
// priority 101 precedes the C++ static initialisers) and is itself compiled for baseline
// x86-64 (cli/CMakeLists.txt), so on a CPU without, say, AVX-512 the binary stops with a
// message naming what is missing and how to rebuild, not with SIGILL somewhere later.
// SPIRL_CPU_GUARD_PRETEND_MISSING=<name> makes the check treat that extension as absent (the
// test of this message, tests/cli/cpu_guard_test.cc).

#include <unistd.h>

#include <cstdlib>
#include <cstring>

#include "cli/cpu_features.h"

namespace spirl::cli {
namespace {

void Append(char* buffer, size_t size, const char* text) {
  const size_t used = std::strlen(buffer);
  if (used + 1 < size) std::strncat(buffer, text, size - used - 1);
}

bool Named(const char* pretend, const char* name) {
  return pretend != nullptr && std::strcmp(pretend, name) == 0;
}

__attribute__((constructor(101))) void CheckCpuSupportsBuild() {
  __builtin_cpu_init();
  const char* pretend = std::getenv("SPIRL_CPU_GUARD_PRETEND_MISSING");
  char missing[512] = "";
#define SPIRL_CHECK_FEATURE(bit, name, macro)                    \
  if (((kBuildCpuFeatures >> (bit)) & 1u) != 0 &&                \
      (!__builtin_cpu_supports(name) || Named(pretend, name))) { \
    Append(missing, sizeof(missing), " ");                       \
    Append(missing, sizeof(missing), name);                      \
  }
  SPIRL_CPU_FEATURES(SPIRL_CHECK_FEATURE)
#undef SPIRL_CHECK_FEATURE
  if (missing[0] == '\0') return;
  char message[1024] = "spirl: this binary was built for a CPU with x86 extensions this CPU lacks:";
  Append(message, sizeof(message), missing);
  Append(message, sizeof(message),
         ".\nThe source build targets the machine it is built on (cmake -DSPIRL_ARCH=auto: "
         "x86-64-v4 where the build machine has AVX-512). Rebuild on this machine, or build "
         "portably for any AVX2 CPU with scripts/build.sh -DSPIRL_ARCH=x86-64-v3 (the container "
         "image is built that way).\n");
  ssize_t written = write(STDERR_FILENO, message, std::strlen(message));
  (void)written;
  _exit(1);
}

}  // namespace
}  // namespace spirl::cli
