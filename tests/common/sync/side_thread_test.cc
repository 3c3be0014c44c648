// SideThread (common/sync/side_thread.h): both halves run, on two threads, every call; the
// owner sees the side's writes after Run; RunPair without a thread runs both in order.

#include "common/sync/side_thread.h"

#include <gtest/gtest.h>

#include <atomic>
#include <thread>
#include <vector>

namespace spirl {
namespace {

TEST(SideThreadTest, RunsBothHalvesOnTwoThreadsAndReturnsAfterBoth) {
  SideThread side;
  std::vector<int> out(2000, 0);
  std::thread::id main_id = std::this_thread::get_id(), side_id;
  for (int call = 0; call < 1000; ++call) {
    RunPair(
        &side,
        [&] {
          out[2 * call + 1] = call;  // plain writes: Run's return must publish them
          side_id = std::this_thread::get_id();
        },
        [&] { out[2 * call] = call; });
    ASSERT_EQ(out[2 * call + 1], call);
    ASSERT_NE(side_id, main_id);
  }
}

TEST(SideThreadTest, WithoutAThreadBothHalvesRunOnTheCallerSideFirst) {
  std::vector<int> order;
  std::thread::id id;
  RunPair(
      nullptr,
      [&] {
        order.push_back(1);
        id = std::this_thread::get_id();
      },
      [&] { order.push_back(2); });
  EXPECT_EQ(order, (std::vector<int>{1, 2}));
  EXPECT_EQ(id, std::this_thread::get_id());
}

TEST(SideThreadTest, DestroyingAnIdleSideThreadJoinsIt) {
  std::atomic<int> runs{0};
  for (int i = 0; i < 50; ++i) {
    SideThread side;
    side.Run([&] { ++runs; }, [&] { ++runs; });
  }
  EXPECT_EQ(runs.load(), 100);
  SideThread never_used;  // destroyed without a Run
}

}  // namespace
}  // namespace spirl
