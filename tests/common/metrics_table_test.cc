// Metrics files read back: numbers and empty cells, a torn last row ignored, bad rows named;
// the learning-curve SVG draws every series.

#include "common/metrics/metrics_table.h"

#include <gtest/gtest.h>

#include <cmath>

#include "common/io/atomic_file.h"
#include "common/io/temp_dir.h"
#include "common/metrics/learning_curve_svg.h"
#include "common/metrics/metrics_csv.h"

namespace spirl::metrics {
namespace {

TEST(MetricsTableTest, ReadsWhatMetricsCsvWrote) {
  auto dir = io::TempDirectory::Create();
  ASSERT_TRUE(dir.ok());
  const std::string path = dir->File("m.csv");
  {
    auto csv = MetricsCsv::Create(path, {"env_steps", "success_rate"});
    ASSERT_TRUE(csv.ok());
    ASSERT_TRUE(csv->Append({1000, 0.25}).ok());
    ASSERT_TRUE(csv->Append({2000, std::nan("")}).ok());
  }
  auto t = ReadMetricsCsv(path);
  ASSERT_TRUE(t.ok()) << t.status().ToString();
  ASSERT_EQ(t->rows.size(), 2u);
  EXPECT_EQ(t->Column("env_steps"), (std::vector<double>{1000, 2000}));
  EXPECT_DOUBLE_EQ(t->Column("success_rate")[0], 0.25);
  EXPECT_TRUE(std::isnan(t->Column("success_rate")[1]));
  EXPECT_TRUE(t->Column("absent").empty());
}

TEST(MetricsTableTest, IgnoresATornLastRowAndNamesABadOne) {
  auto dir = io::TempDirectory::Create();
  ASSERT_TRUE(dir.ok());
  ASSERT_TRUE(io::WriteFileAtomically(dir->File("torn.csv"), "a,b\n1,2\n3,").ok());
  auto torn = ReadMetricsCsv(dir->File("torn.csv"));
  ASSERT_TRUE(torn.ok());
  EXPECT_EQ(torn->rows.size(), 1u);
  ASSERT_TRUE(io::WriteFileAtomically(dir->File("bad.csv"), "a,b\n1,2\n3,x\n").ok());
  auto bad = ReadMetricsCsv(dir->File("bad.csv"));
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("bad.csv:3"), std::string::npos) << bad.status().ToString();
  EXPECT_EQ(ReadMetricsCsv(dir->File("missing.csv")).status().code(), StatusCode::kNotFound);
}

TEST(LearningCurveSvgTest, DrawsOnePolylinePerSeriesWithItsName) {
  std::string svg = LearningCurveSvg("t", "success rate",
                                     {{"deterministic", {0, 1000, 2000}, {0, 0.5, 1.0}},
                                      {"stochastic", {0, 1000, 2000}, {0, std::nan(""), 0.8}}});
  EXPECT_NE(svg.find("<svg"), std::string::npos);
  size_t polylines = 0;
  for (size_t p = svg.find("<polyline"); p != std::string::npos; p = svg.find("<polyline", p + 1))
    ++polylines;
  EXPECT_EQ(polylines, 2u);
  EXPECT_NE(svg.find("deterministic"), std::string::npos);
  EXPECT_NE(svg.find("stochastic"), std::string::npos);
}

}  // namespace
}  // namespace spirl::metrics
