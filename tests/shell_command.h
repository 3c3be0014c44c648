#pragma once
// Test helper: runs a shell command (the built `spirl` binary, mostly) and captures its
// stdout; callers append " 2>&1" to capture stderr too.

#include <sys/wait.h>

#include <cstdio>
#include <string>

namespace spirl::testing_support {

// Runs `command` through /bin/sh; appends its stdout to `out`; returns its exit status
// (-1 when it could not be started or did not exit normally).
inline int RunShellCommand(const std::string& command, std::string* out) {
  FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr) return -1;
  char buffer[4096];
  size_t n;
  while ((n = fread(buffer, 1, sizeof(buffer), pipe)) > 0) out->append(buffer, n);
  const int status = pclose(pipe);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

}  // namespace spirl::testing_support
