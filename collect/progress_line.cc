#include "collect/progress_line.h"

namespace spirl::collect {

void ProgressLine::Update(int64_t episodes, double seconds, const std::string& counts) {
  const int percent = static_cast<int>(100 * episodes / total_);
  if (!rewrite_ && percent / 10 == last_decile_) return;
  last_decile_ = percent / 10;
  std::fprintf(out_, "%scollect: %3d%%  %s  %.1fs%s", rewrite_ ? "\r" : "", percent, counts.c_str(),
               seconds, rewrite_ ? "" : "\n");
}

void ProgressLine::Finish() {
  if (rewrite_) std::fprintf(out_, "\n");
}

}  // namespace spirl::collect
