// Kitchen collection: dataset round trip, independence of the worker count, per-subtask
// success counts, option checks, and the collect config's defaults.
#include "collect/kitchen/kitchen_collector.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "collect/kitchen/kitchen_collect_config.h"
#include "common/dataset/dataset_reader.h"
#include "common/dataset/dataset_writer.h"
#include "common/io/temp_dir.h"

namespace spirl::collect {
namespace {

KitchenCollectOptions Small(int episodes, int workers) {
  KitchenCollectOptions options;
  options.num_episodes = episodes;
  options.num_workers = workers;
  options.seed = 42;
  return options;
}

std::vector<dataset::Episode> Collect(const KitchenCollectOptions& options,
                                      KitchenCollectSummary* summary = nullptr) {
  std::vector<dataset::Episode> episodes;
  auto result = CollectKitchenEpisodes(options, [&](const dataset::Episode& e) {
    episodes.push_back(e);
    return OkStatus();
  });
  EXPECT_TRUE(result.ok()) << result.status().ToString();
  if (summary != nullptr && result.ok()) *summary = *result;
  return episodes;
}

TEST(KitchenCollectorTest, DatasetRoundTripsWithTheHeaderAndEveryEpisode) {
  const KitchenCollectOptions options = Small(6, 2);
  auto dir = io::TempDirectory::Create("spirl_kitchen_collect_");
  ASSERT_TRUE(dir.ok());
  const std::string path = dir->File("kitchen.spirlds");
  auto writer = dataset::DatasetWriter::Create(path, KitchenDatasetHeader(options));
  ASSERT_TRUE(writer.ok()) << writer.status().ToString();
  std::vector<dataset::Episode> written;
  auto summary = CollectKitchenEpisodes(options, [&](const dataset::Episode& e) {
    written.push_back(e);
    return (*writer)->Append(e);
  });
  ASSERT_TRUE(summary.ok()) << summary.status().ToString();
  ASSERT_TRUE((*writer)->Close().ok());
  EXPECT_EQ(summary->episodes, 6);
  EXPECT_GE(summary->overall_success_rate(), 0.7);

  auto reader = dataset::DatasetReader::Open(path);
  ASSERT_TRUE(reader.ok()) << reader.status().ToString();
  const dataset::DatasetHeader& header = (*reader)->header();
  EXPECT_EQ(header.domain, "kitchen");
  EXPECT_EQ(header.obs_dim, 31);
  EXPECT_EQ(header.action_dim, 4);
  EXPECT_EQ(header.PartNameOf(0), "ee_position");
  EXPECT_EQ(header.PartNameOf(10), "kettle");
  EXPECT_EQ(header.PartNameOf(30), "completed");
  EXPECT_NE(header.generator.find("action_noise=0.1"), std::string::npos);
  dataset::Episode episode;
  size_t k = 0;
  while (true) {
    auto more = (*reader)->Next(&episode);
    ASSERT_TRUE(more.ok()) << more.status().ToString();
    if (!*more) break;
    ASSERT_LT(k, written.size());
    EXPECT_EQ(episode.seed, written[k].seed);
    EXPECT_EQ(episode.success, written[k].success);
    EXPECT_EQ(episode.observations, written[k].observations);
    EXPECT_EQ(episode.actions, written[k].actions);
    EXPECT_EQ(episode.rewards, written[k].rewards);
    ++k;
  }
  EXPECT_EQ(k, written.size());
}

TEST(KitchenCollectorTest, EpisodesDependOnTheSeedNotOnTheWorkerCount) {
  const std::vector<dataset::Episode> one = Collect(Small(3, 1));
  const std::vector<dataset::Episode> two = Collect(Small(3, 2));
  ASSERT_EQ(one.size(), 3u);
  ASSERT_EQ(two.size(), 3u);
  for (size_t k = 0; k < one.size(); ++k) {
    EXPECT_EQ(one[k].seed, two[k].seed);
    EXPECT_EQ(one[k].actions, two[k].actions) << "episode " << k;
  }
}

TEST(KitchenCollectorTest, RewardsCountTheSubtasksDoneAndTheSummaryCountsPerSubtask) {
  KitchenCollectSummary summary;
  const std::vector<dataset::Episode> episodes = Collect(Small(8, 2), &summary);
  int64_t attempted = 0, succeeded = 0;
  for (int i = 0; i < envs::kitchen::kNumSubtasks; ++i) {
    attempted += summary.subtasks.attempted[i];
    succeeded += summary.subtasks.succeeded[i];
    EXPECT_LE(summary.subtasks.succeeded[i], summary.subtasks.attempted[i]);
  }
  EXPECT_GE(attempted, 3 * 8);
  EXPECT_LE(attempted, 4 * 8);
  double reward = 0;
  int64_t steps = 0;
  for (const dataset::Episode& e : episodes) {
    for (float r : e.rewards) {
      EXPECT_TRUE(r == 0.0f || r == 1.0f) << "a reward of " << r;
      reward += r;
    }
    steps += e.length();
    EXPECT_LE(e.length(), 280);
  }
  EXPECT_EQ(steps, summary.steps);
  EXPECT_EQ(summary.complete_plans, 8) << "every plan runs to its end within 280 steps";
  // Every success earned its reward; a subtask done by accident earns one too.
  EXPECT_GE(reward, static_cast<double>(succeeded));
}

TEST(KitchenCollectorTest, BadOptionsAreRefusedNamingTheField) {
  KitchenCollectOptions o = Small(1, 1);
  o.min_subtasks = 0;
  EXPECT_NE(ValidateKitchenCollectOptions(o).message().find("subtasks"), std::string::npos);
  o = Small(1, 1);
  o.max_subtasks = 5;
  EXPECT_FALSE(ValidateKitchenCollectOptions(o).ok());
  o = Small(1, 1);
  o.policy.action_noise = -0.1;
  EXPECT_NE(ValidateKitchenCollectOptions(o).message().find("action_noise"), std::string::npos);
  o = Small(1, 1);
  o.max_target_run = 5;
  EXPECT_NE(ValidateKitchenCollectOptions(o).message().find("max_target_run"), std::string::npos);
  o = Small(0, 1);
  EXPECT_FALSE(ValidateKitchenCollectOptions(o).ok());
}

TEST(KitchenCollectorTest, CollectConfigDefaultsAreTheDefaultDatasetAndRoundTrip) {
  auto defaults = KitchenCollectOptionsFromConfig(proto::KitchenCollectConfig());
  ASSERT_TRUE(defaults.ok()) << defaults.status().ToString();
  EXPECT_EQ(defaults->num_episodes, 2000);
  EXPECT_EQ(defaults->max_steps, 280);
  EXPECT_EQ(defaults->min_subtasks, 3);
  EXPECT_EQ(defaults->max_subtasks, 4);
  EXPECT_EQ(defaults->max_target_run, 2);
  EXPECT_DOUBLE_EQ(defaults->policy.action_noise, 0.1);
  EXPECT_FALSE(defaults->env.ordered_rewards);
  EXPECT_FALSE(defaults->env.end_when_done);
  EXPECT_EQ(KitchenCollectOutput(proto::KitchenCollectConfig()), "data/kitchen.spirlds");
  KitchenCollectOptions o = *defaults;
  o.num_episodes = 7;
  o.policy.action_noise = 0.0;
  o.min_subtasks = 1;
  o.max_target_run = 0;
  auto again = KitchenCollectOptionsFromConfig(KitchenCollectConfigFromOptions(o, "x.spirlds"));
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(again->num_episodes, 7);
  EXPECT_EQ(again->min_subtasks, 1);
  EXPECT_EQ(again->max_target_run, 0) << "0 (any order) must survive the round trip";
  EXPECT_DOUBLE_EQ(again->policy.action_noise, 0.0);
}

}  // namespace
}  // namespace spirl::collect
