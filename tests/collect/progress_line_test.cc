#include "collect/progress_line.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <string>

namespace spirl::collect {
namespace {

// Everything written to `file` so far.
std::string Contents(std::FILE* file) {
  std::fflush(file);
  std::rewind(file);
  std::string text;
  for (int c = std::fgetc(file); c != EOF; c = std::fgetc(file)) text += static_cast<char>(c);
  return text;
}

TEST(ProgressLineTest, PrintsALineEachTenthOfTheRunElsewhereThanATerminal) {
  std::FILE* file = std::tmpfile();
  ASSERT_NE(file, nullptr);
  ProgressLine line(file, /*rewrite=*/false, /*total=*/200);
  line.Update(10, 0.5, "10 episodes");
  line.Update(19, 0.75, "19 episodes");  // still the first tenth
  line.Update(20, 1.0, "20 episodes");
  line.Update(200, 9.25, "200 episodes");
  line.Finish();
  EXPECT_EQ(Contents(file),
            "collect:   5%  10 episodes  0.5s\n"
            "collect:  10%  20 episodes  1.0s\n"
            "collect: 100%  200 episodes  9.2s\n");
  std::fclose(file);
}

TEST(ProgressLineTest, RewritesOneLineOnATerminalAndEndsItOnFinish) {
  std::FILE* file = std::tmpfile();
  ASSERT_NE(file, nullptr);
  ProgressLine line(file, /*rewrite=*/true, /*total=*/4);
  line.Update(1, 0.5, "a");
  line.Update(1, 0.6, "b");  // the same tenth is redrawn on a terminal
  line.Update(4, 1.0, "c");
  line.Finish();
  EXPECT_EQ(Contents(file),
            "\rcollect:  25%  a  0.5s\rcollect:  25%  b  0.6s\rcollect: 100%  c  1.0s\n");
  std::fclose(file);
}

}  // namespace
}  // namespace spirl::collect
