// ByteBudget and RequestSlots: reservations within the limit, refusals beyond it, bytes and
// slots returned on release or destruction, growth, and the peak.

#include "replay/server/byte_budget.h"

#include <gtest/gtest.h>

#include <thread>
#include <vector>

namespace spirl::replay {
namespace {

TEST(ByteBudgetTest, ReservesWithinTheLimitAndGivesBytesBackOnRelease) {
  ByteBudget budget(100);
  std::optional<ByteBudget::Reservation> a = budget.TryReserve(60);
  ASSERT_TRUE(a.has_value());
  EXPECT_FALSE(budget.TryReserve(41).has_value());
  std::optional<ByteBudget::Reservation> b = budget.TryReserve(40);
  ASSERT_TRUE(b.has_value());
  EXPECT_EQ(budget.used(), 100);
  a->Release();
  EXPECT_EQ(budget.used(), 40);
  a->Release();  // idempotent
  EXPECT_EQ(budget.used(), 40);
  { ByteBudget::Reservation moved = std::move(*b); }  // destroyed: returned
  EXPECT_EQ(budget.used(), 0);
  EXPECT_EQ(budget.peak(), 100);
}

TEST(ByteBudgetTest, GrowsAReservationOnlyWithinTheLimit) {
  ByteBudget budget(100);
  ByteBudget::Reservation r;  // empty
  ASSERT_TRUE(budget.TryGrow(&r, 30));
  ASSERT_TRUE(budget.TryGrow(&r, 50));
  EXPECT_EQ(r.bytes(), 80);
  EXPECT_FALSE(budget.TryGrow(&r, 21));
  EXPECT_EQ(budget.used(), 80);
  r.Release();
  EXPECT_EQ(budget.used(), 0);
}

TEST(ByteBudgetTest, ConcurrentReservationsNeverExceedTheLimit) {
  ByteBudget budget(1000);
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&] {
      for (int i = 0; i < 20000; ++i) {
        std::optional<ByteBudget::Reservation> r = budget.TryReserve(1 + i % 300);
        EXPECT_LE(budget.used(), 1000);
      }
    });
  }
  for (std::thread& t : threads) t.join();
  EXPECT_EQ(budget.used(), 0);
  EXPECT_LE(budget.peak(), 1000);
}

TEST(RequestSlotsTest, HandsOutAtMostTheLimitAndSlotsOutliveTheirOwner) {
  std::optional<RequestSlots::Slot> kept;
  {
    RequestSlots slots(2);
    std::optional<RequestSlots::Slot> a = slots.TryTake(), b = slots.TryTake();
    ASSERT_TRUE(a && b);
    EXPECT_FALSE(slots.TryTake().has_value());
    a->Release();
    EXPECT_EQ(slots.used(), 1);
    EXPECT_TRUE(slots.TryTake().has_value());  // taken and dropped at once
    kept = std::move(b);
  }
  kept->Release();  // the count it shares is still alive
}

}  // namespace
}  // namespace spirl::replay
