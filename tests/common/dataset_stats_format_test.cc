#include "common/dataset/dataset_stats_format.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace spirl::dataset {
namespace {

using ::testing::HasSubstr;

DatasetStats MakeStats() {
  DatasetStats stats;
  stats.header.domain = "maze";
  stats.header.obs_dim = 2;
  stats.header.action_dim = 1;
  stats.header.obs_parts = {{"position", 0, 2}};
  stats.header.generator = "spirl collect \"maze.pbtxt\"\t--seed 3";
  stats.episodes = 2;
  stats.steps = 5;
  stats.min_length = 2;
  stats.mean_length = 2.5;
  stats.max_length = 3;
  stats.success_fraction = 0.5;
  stats.observation = {{5, 1.5, 0.5, 0.0, 3.0}, {5, -1.0, 2.0, -4.0, 1.0}};
  stats.action = {{5, 0.25, 0.1, 0.0, 0.5}};
  stats.reward = {5, 0.2, 0.4, 0.0, 1.0};
  stats.episode_return = {2, 0.5, 0.5, 0.0, 1.0};
  return stats;
}

TEST(DatasetStatsFormatTest, JsonIsOneLineWithEveryField) {
  const std::string json = FormatDatasetStatsJson(MakeStats(), "data/m.spirlds");
  EXPECT_EQ(json,
            "{\"path\":\"data/m.spirlds\",\"header\":{\"format_version\":1,\"domain\":\"maze\","
            "\"obs_dim\":2,\"action_dim\":1,\"obs_parts\":[{\"name\":\"position\",\"offset\":0,"
            "\"size\":2}],\"generator\":\"spirl collect \\\"maze.pbtxt\\\"\\t--seed 3\"},"
            "\"episodes\":2,\"steps\":5,\"length\":{\"min\":2,\"mean\":2.5,\"max\":3},"
            "\"success_fraction\":0.5,"
            "\"reward\":{\"mean\":0.2,\"std\":0.4,\"min\":0,\"max\":1},"
            "\"episode_return\":{\"mean\":0.5,\"std\":0.5,\"min\":0,\"max\":1},"
            "\"observation\":[{\"mean\":1.5,\"std\":0.5,\"min\":0,\"max\":3},"
            "{\"mean\":-1,\"std\":2,\"min\":-4,\"max\":1}],"
            "\"action\":[{\"mean\":0.25,\"std\":0.1,\"min\":0,\"max\":0.5}]}");
}

TEST(DatasetStatsFormatTest, JsonQuoteEscapesQuotesBackslashesAndControlCharacters) {
  EXPECT_EQ(JsonQuote("a\"b\\c\n\x01é"), "\"a\\\"b\\\\c\\n\\u0001é\"");
}

TEST(DatasetStatsFormatTest, TextNamesHeaderFieldsAndLabelsDimensionsWithTheirPart) {
  const std::string text = FormatDatasetStatsText(MakeStats(), "data/m.spirlds");
  EXPECT_THAT(text, HasSubstr("dataset:          data/m.spirlds\n"));
  EXPECT_THAT(text, HasSubstr("domain:           maze\n"));
  EXPECT_THAT(text, HasSubstr("obs parts:        position [0, 2)\n"));
  EXPECT_THAT(text, HasSubstr("episodes:         2\n"));
  EXPECT_THAT(text, HasSubstr("episode length:   min 2  mean 2.5  max 3\n"));
  EXPECT_THAT(text, HasSubstr("success fraction: 0.5\n"));
  EXPECT_THAT(text, HasSubstr("  obs[1]     position"));
  EXPECT_THAT(text, HasSubstr("  act[0]"));
}

}  // namespace
}  // namespace spirl::dataset
