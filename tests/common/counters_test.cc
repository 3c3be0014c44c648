// Tests of common/io/counters: named integer counters in a TensorSet (exact beyond 2^24 and
// 2^32, through the tensor file), their errors naming the counter, and the upgrade of the
// legacy float encoding (24-bit halves) that checkpoints used before.

#include "common/io/counters.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "common/io/tensor_io.h"

namespace spirl::io {
namespace {

bool Mentions(const Status& s, const std::string& text) {
  return s.message().find(text) != std::string::npos;
}

proto::Tensor* AddTensor(proto::TensorSet* set, const std::string& name, int64_t rows, int64_t cols,
                         const std::vector<float>& data) {
  proto::Tensor* t = set->add_tensors();
  t->set_name(name);
  t->add_shape(rows);
  t->add_shape(cols);
  for (float f : data) t->add_data(f);
  return t;
}

TEST(CountersTest, ValuesBeyondTwoToThe24And32RoundTripExactlyThroughATensorFile) {
  int64_t zero = 0, above24 = (int64_t{1} << 24) + 1, above32 = (int64_t{1} << 32) + 3,
          big = std::numeric_limits<int64_t>::max();
  proto::TensorSet set;
  Eigen::MatrixXf w = Eigen::MatrixXf::Constant(2, 1, 0.5f);
  ASSERT_TRUE(PackTensors({{"w", &w}}, &set).ok());
  ASSERT_TRUE(PackCounters({{"a/zero", &zero}, {"a/above24", &above24}}, &set).ok());
  ASSERT_TRUE(PackCounters({{"b/above32", &above32}, {"b/max", &big}}, &set).ok());
  ASSERT_EQ(set.counters_size(), 4);
  EXPECT_EQ(set.counters(2).name(), "b/above32");  // in the writer's order

  auto decoded = DecodeTensorFile(EncodeTensorFile(set), "memory");
  ASSERT_TRUE(decoded.ok()) << decoded.status().ToString();
  int64_t r0 = -1, r24 = -1, r32 = -1, rmax = -1;
  // Order of `expected` need not match the file's.
  const Status s = UnpackCounters(
      *decoded, {{"b/max", &rmax}, {"a/zero", &r0}, {"b/above32", &r32}, {"a/above24", &r24}});
  ASSERT_TRUE(s.ok()) << s.ToString();
  EXPECT_EQ(r0, 0);
  EXPECT_EQ(r24, 16777217);
  EXPECT_EQ(r32, 4294967299);
  EXPECT_EQ(rmax, std::numeric_limits<int64_t>::max());
  auto found = FindCounter(*decoded, "b/above32");
  ASSERT_TRUE(found.ok());
  EXPECT_EQ(*found, 4294967299);
  // The tensors are untouched by the counters, and UnpackTensors ignores the counters.
  Eigen::MatrixXf w2(2, 1);
  EXPECT_TRUE(UnpackTensors(*decoded, {{"w", &w2}}).ok());
  EXPECT_EQ(w2, w);
}

TEST(CountersTest, AMissingCounterIsAnErrorNamingItAndNothingIsWritten) {
  int64_t a = 5;
  proto::TensorSet set;
  ASSERT_TRUE(PackCounters({{"trainer/updates", &a}}, &set).ok());
  int64_t updates = -1, episodes = -1;
  const Status s =
      UnpackCounters(set, {{"trainer/updates", &updates}, {"trainer/episodes", &episodes}});
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_TRUE(Mentions(s, "\"trainer/episodes\": missing")) << s.ToString();
  EXPECT_EQ(updates, -1);  // all or nothing
  auto found = FindCounter(set, "trainer/episodes");
  EXPECT_FALSE(found.ok());
  EXPECT_TRUE(Mentions(found.status(), "trainer/episodes")) << found.status().ToString();
}

TEST(CountersTest, MalformedUnexpectedAndDuplicateCountersAreErrorsNamingThem) {
  int64_t a = 1, b = 2;
  proto::TensorSet set;
  ASSERT_TRUE(PackCounters({{"a", &a}, {"b", &b}}, &set).ok());
  int64_t ra = 0;
  Status s = UnpackCounters(set, {{"a", &ra}});
  EXPECT_TRUE(Mentions(s, "\"b\": unexpected")) << s.ToString();

  // Above INT64_MAX (a uint64 on disk that no int64 counter can hold).
  set.mutable_counters(0)->set_value(uint64_t{1} << 63);
  int64_t rb = 0;
  s = UnpackCounters(set, {{"a", &ra}, {"b", &rb}});
  EXPECT_TRUE(Mentions(s, "\"a\": value 9223372036854775808")) << s.ToString();
  EXPECT_EQ(rb, 0);

  set.mutable_counters(0)->set_value(1);
  set.mutable_counters(1)->set_name("a");
  s = UnpackCounters(set, {{"a", &ra}});
  EXPECT_TRUE(Mentions(s, "\"a\": present more than once")) << s.ToString();

  // Writing: negative, duplicate (also across calls), empty and null are refused.
  int64_t negative = -1;
  proto::TensorSet out;
  s = PackCounters({{"n", &negative}}, &out);
  EXPECT_TRUE(Mentions(s, "\"n\": negative value -1")) << s.ToString();
  EXPECT_EQ(out.counters_size(), 0);
  EXPECT_TRUE(Mentions(PackCounters({{"a", &a}, {"a", &b}}, &out), "\"a\": duplicate"));
  ASSERT_TRUE(PackCounters({{"a", &a}}, &out).ok());
  EXPECT_TRUE(Mentions(PackCounters({{"a", &b}}, &out), "\"a\": duplicate"));
  EXPECT_FALSE(PackCounters({{"", &a}}, &out).ok());
  EXPECT_FALSE(PackCounters({{"z", nullptr}}, &out).ok());
}

TEST(CountersTest, CountersUnderAPrefix) {
  int64_t a = 1;
  auto named = CountersUnderPrefix({{"w/step", &a}}, "optimizer/policy");
  ASSERT_EQ(named.size(), 1u);
  EXPECT_EQ(named[0].name, "optimizer/policy/w/step");
  EXPECT_EQ(named[0].value, &a);
  EXPECT_EQ(CountersUnderPrefix({{"w/step", &a}}, "")[0].name, "w/step");
}

TEST(LegacyCountersTest, DecodesTheHighAndLow24BitHalves) {
  EXPECT_EQ(*DecodeLegacyCounter(0.0f, 0.0f), 0);
  EXPECT_EQ(*DecodeLegacyCounter(0.0f, 16777215.0f), 16777215);
  EXPECT_EQ(*DecodeLegacyCounter(1.0f, 1.0f), 16777217);
  EXPECT_EQ(*DecodeLegacyCounter(7358.0f, 10033684.0f), 123456789012);  // above 2^32
  EXPECT_FALSE(DecodeLegacyCounter(0.5f, 0.0f).ok());
  EXPECT_FALSE(DecodeLegacyCounter(0.0f, -1.0f).ok());
  EXPECT_FALSE(DecodeLegacyCounter(16777216.0f, 0.0f).ok());
  EXPECT_FALSE(DecodeLegacyCounter(0.0f, std::numeric_limits<float>::quiet_NaN()).ok());
}

TEST(LegacyCountersTest, AColumnTensorBecomesNamedCounters) {
  proto::TensorSet set;
  set.set_format_version(kTensorSetFormatVersion);
  AddTensor(&set, "w", 1, 1, {2.0f});
  // Column-major 2 x 3: columns {0, 5}, {1, 1}, {7358, 10033684}.
  AddTensor(&set, "old/counters", 2, 3, {0.0f, 5.0f, 1.0f, 1.0f, 7358.0f, 10033684.0f});
  ASSERT_TRUE(UpgradeLegacyCounterColumns(&set, "old/counters", {"x", "y", "z"}).ok());
  ASSERT_EQ(set.tensors_size(), 1);  // the legacy tensor is gone
  EXPECT_EQ(set.tensors(0).name(), "w");
  int64_t x = 0, y = 0, z = 0;
  ASSERT_TRUE(UnpackCounters(set, {{"x", &x}, {"y", &y}, {"z", &z}}).ok());
  EXPECT_EQ(x, 5);
  EXPECT_EQ(y, 16777217);
  EXPECT_EQ(z, 123456789012);
  // A set without the tensor (a new checkpoint) is left alone.
  EXPECT_TRUE(UpgradeLegacyCounterColumns(&set, "old/counters", {"x", "y", "z"}).ok());
  EXPECT_EQ(set.counters_size(), 3);
}

TEST(LegacyCountersTest, MalformedLegacyTensorsAreErrorsNamingThem) {
  proto::TensorSet set;
  AddTensor(&set, "old/counters", 2, 2, {0.0f, 5.0f, 0.0f, 6.0f});
  Status s = UpgradeLegacyCounterColumns(&set, "old/counters", {"x", "y", "z"});
  EXPECT_TRUE(Mentions(s, "\"old/counters\": expected [2, 3]")) << s.ToString();
  s = UpgradeLegacyCounterColumns(&set, "old/counters", {"x", "y"});
  EXPECT_TRUE(s.ok()) << s.ToString();

  proto::TensorSet bad;
  AddTensor(&bad, "old/counters", 2, 2, {0.0f, 5.0f, 0.0f, 6.5f});
  s = UpgradeLegacyCounterColumns(&bad, "old/counters", {"x", "y"});
  EXPECT_TRUE(Mentions(s, "column 1 (y)")) << s.ToString();
  EXPECT_EQ(bad.tensors_size(), 1);  // unchanged on error
  EXPECT_EQ(bad.counters_size(), 0);

  proto::TensorSet both;
  AddTensor(&both, "old/counters", 2, 1, {0.0f, 5.0f});
  int64_t x = 5;
  ASSERT_TRUE(PackCounters({{"x", &x}}, &both).ok());
  s = UpgradeLegacyCounterColumns(&both, "old/counters", {"x"});
  EXPECT_TRUE(Mentions(s, "\"x\": stored both")) << s.ToString();
}

TEST(LegacyCountersTest, StepTensorsBecomeNamedCounters) {
  proto::TensorSet set;
  AddTensor(&set, "opt/w/step", 1, 2, {1.0f, 1.0f});
  AddTensor(&set, "opt/w/exp_avg", 1, 2, {1.0f, 1.0f});  // not a counter: kept
  ASSERT_TRUE(UpgradeLegacyCounterTensors(&set, {"opt/w/step", "opt/b/step"}).ok());
  ASSERT_EQ(set.tensors_size(), 1);
  EXPECT_EQ(set.tensors(0).name(), "opt/w/exp_avg");
  auto step = FindCounter(set, "opt/w/step");
  ASSERT_TRUE(step.ok());
  EXPECT_EQ(*step, 16777217);
  EXPECT_FALSE(FindCounter(set, "opt/b/step").ok());  // absent stays absent (then "missing")

  proto::TensorSet bad;
  AddTensor(&bad, "opt/w/step", 1, 3, {0.0f, 1.0f, 2.0f});
  Status s = UpgradeLegacyCounterTensors(&bad, {"opt/w/step"});
  EXPECT_TRUE(Mentions(s, "\"opt/w/step\": expected [1, 2]")) << s.ToString();
  proto::TensorSet negative;
  AddTensor(&negative, "opt/w/step", 1, 2, {0.0f, -3.0f});
  s = UpgradeLegacyCounterTensors(&negative, {"opt/w/step"});
  EXPECT_TRUE(Mentions(s, "opt/w/step")) << s.ToString();
}

}  // namespace
}  // namespace spirl::io
