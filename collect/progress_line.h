#pragma once
// The progress line of a collection on a stream: "collect:  42%  <counts>  3.1s". On a
// terminal the line rewrites itself in place; elsewhere a new line is printed each time the
// run enters another tenth of its episodes. Not thread-safe: call it from one thread (the
// collectors call their progress callback on the caller's thread).

#include <cstdint>
#include <cstdio>
#include <string>

namespace spirl::collect {

// One collection's progress line, out of `total` episodes.
class ProgressLine {
 public:
  // Prints to `out`; `rewrite` (for a terminal) redraws one line with '\r'.
  ProgressLine(std::FILE* out, bool rewrite, int64_t total)
      : out_(out), rewrite_(rewrite), total_(total) {}

  // Reports `episodes` done after `seconds`; `counts` is the domain's part of the line
  // ("120 episodes  30000 steps  towers 0.812"). Elsewhere than a terminal, prints only
  // when the tenth of the run changed since the last line.
  void Update(int64_t episodes, double seconds, const std::string& counts);

  // Ends a rewritten line with its newline (prints nothing elsewhere).
  void Finish();

 private:
  std::FILE* out_;
  bool rewrite_;
  int64_t total_;
  int last_decile_ = -1;
};

}  // namespace spirl::collect
