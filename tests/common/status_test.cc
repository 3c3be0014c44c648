#include "common/status.h"

#include <gtest/gtest.h>

namespace spirl {
namespace {

StatusOr<int> ParsePositive(int x) {
  if (x <= 0) return InvalidArgumentError("x must be positive, got " + std::to_string(x));
  return x;
}

Status DoubleIt(int x, int* out) {
  SPIRL_ASSIGN_OR_RETURN(int v, ParsePositive(x));
  *out = 2 * v;
  return OkStatus();
}

TEST(StatusTest, AssignOrReturnPropagatesErrorsAndValues) {
  int out = 0;
  EXPECT_TRUE(DoubleIt(4, &out).ok());
  EXPECT_EQ(out, 8);
  Status s = DoubleIt(-1, &out);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(s.ToString(), "INVALID_ARGUMENT: x must be positive, got -1");
  EXPECT_EQ(s.WithContext("config.pbtxt").message(), "config.pbtxt: x must be positive, got -1");
}

TEST(StatusDeathTest, ValueOnErrorAborts) {
  StatusOr<int> bad = NotFoundError("nope");
  EXPECT_DEATH((void)bad.value(), "nope");
}

}  // namespace
}  // namespace spirl
