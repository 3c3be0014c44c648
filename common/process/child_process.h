#pragma once
// ChildProcess: one supervised child program (fork + exec), its output appended to a log
// file, in its own process group so a terminal's Ctrl-C reaches only the supervisor, which
// then stops children in order. A child also gets SIGTERM if the supervisor dies.
// Threading: one thread drives a ChildProcess.

#include <sys/types.h>

#include <chrono>
#include <optional>
#include <string>
#include <vector>

#include "common/status.h"

namespace spirl::process {

// How a child ended: exit code, or the signal that killed it.
struct ExitInfo {
  int exit_code = -1;  // >= 0 when it exited
  int signal = 0;      // > 0 when a signal killed it
  bool ok() const { return exit_code == 0; }
  std::string ToString() const;
};

class ChildProcess {
 public:
  // Starts `argv` (argv[0] is the program path) with stdout and stderr appended to
  // `log_path` (created; empty = inherit the supervisor's). Errors: Internal when fork or
  // the log file fail; an exec failure shows up as exit code 127.
  static StatusOr<ChildProcess> Start(std::vector<std::string> argv, const std::string& log_path);

  ChildProcess(ChildProcess&& other) noexcept;
  ChildProcess& operator=(ChildProcess&& other) noexcept;
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;
  // Kills (SIGKILL) and reaps a child that is still running.
  ~ChildProcess();

  // Non-blocking: the exit info once the child has ended, nullopt while it runs.
  std::optional<ExitInfo> Poll();
  // Sends `signal` to the child (no-op once it ended).
  void Signal(int signal);
  // SIGTERM, then SIGKILL if it has not ended within `grace`; returns how it ended.
  ExitInfo Stop(std::chrono::milliseconds grace);
  // Waits up to `timeout` for the child to end on its own.
  std::optional<ExitInfo> Wait(std::chrono::milliseconds timeout);

  pid_t pid() const { return pid_; }
  bool running() const { return pid_ > 0 && !exit_; }
  const std::vector<std::string>& argv() const { return argv_; }

 private:
  ChildProcess(pid_t pid, std::vector<std::string> argv) : pid_(pid), argv_(std::move(argv)) {}
  pid_t pid_ = -1;
  std::vector<std::string> argv_;
  std::optional<ExitInfo> exit_;
};

}  // namespace spirl::process
