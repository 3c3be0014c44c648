#pragma once
// RunningStats: count, mean, population standard deviation, min and max of a stream of
// values in one pass (Welford's update in double precision, so long streams stay accurate).

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

namespace spirl::dataset {

// Summary of the values seen so far; all zero before the first value.
struct SummaryStats {
  int64_t count = 0;
  double mean = 0.0;
  double std = 0.0;  // population standard deviation (divides by count)
  double min = 0.0;
  double max = 0.0;
};

// Accumulates values one at a time.
class RunningStats {
 public:
  void Add(double x) {
    ++count_;
    const double delta = x - mean_;
    mean_ += delta / static_cast<double>(count_);
    m2_ += delta * (x - mean_);
    min_ = std::min(min_, x);
    max_ = std::max(max_, x);
  }

  SummaryStats Summary() const {
    if (count_ == 0) return SummaryStats{};
    return SummaryStats{count_, mean_, std::sqrt(std::max(0.0, m2_ / count_)), min_, max_};
  }

 private:
  int64_t count_ = 0;
  double mean_ = 0.0;
  double m2_ = 0.0;
  double min_ = std::numeric_limits<double>::infinity();
  double max_ = -std::numeric_limits<double>::infinity();
};

}  // namespace spirl::dataset
