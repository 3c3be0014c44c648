// Block-stacking collection: dataset round trip, independence of the worker count, option
// checks, and the `spirl collect --domain block_stack` command.
#include "collect/block_stack/block_stack_collector.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "collect/block_stack/block_stack_collect_config.h"
#include "common/dataset/dataset_reader.h"
#include "common/dataset/dataset_writer.h"
#include "common/io/temp_dir.h"
#include "tests/shell_command.h"

namespace spirl::collect {
namespace {

BlockStackCollectOptions Small(int episodes, int workers) {
  BlockStackCollectOptions options;
  options.num_episodes = episodes;
  options.num_workers = workers;
  options.seed = 42;
  return options;
}

std::vector<dataset::Episode> Collect(const BlockStackCollectOptions& options,
                                      BlockStackCollectSummary* summary = nullptr) {
  std::vector<dataset::Episode> episodes;
  auto result = CollectBlockStackEpisodes(options, [&](const dataset::Episode& e) {
    episodes.push_back(e);
    return OkStatus();
  });
  EXPECT_TRUE(result.ok()) << result.status().ToString();
  if (summary != nullptr && result.ok()) *summary = *result;
  return episodes;
}

TEST(BlockStackCollectorTest, DatasetRoundTripsWithTheHeaderAndEveryEpisode) {
  const BlockStackCollectOptions options = Small(12, 2);
  auto dir = io::TempDirectory::Create("spirl_block_collect_");
  ASSERT_TRUE(dir.ok());
  const std::string path = dir->File("blocks.spirlds");
  auto writer = dataset::DatasetWriter::Create(path, BlockStackDatasetHeader(options));
  ASSERT_TRUE(writer.ok()) << writer.status().ToString();
  std::vector<dataset::Episode> written;
  auto summary = CollectBlockStackEpisodes(options, [&](const dataset::Episode& e) {
    written.push_back(e);
    return (*writer)->Append(e);
  });
  ASSERT_TRUE(summary.ok()) << summary.status().ToString();
  ASSERT_TRUE((*writer)->Close().ok());
  EXPECT_EQ(summary->episodes, 12);
  EXPECT_GT(summary->towers_attempted, 12);
  EXPECT_GT(summary->success_rate(), 0.8);

  auto reader = dataset::DatasetReader::Open(path);
  ASSERT_TRUE(reader.ok()) << reader.status().ToString();
  const dataset::DatasetHeader& header = (*reader)->header();
  EXPECT_EQ(header.domain, "block_stack");
  EXPECT_EQ(header.obs_dim, 8 + 3 * 5 + 2 * 4);
  EXPECT_EQ(header.PartNameOf(8 + 3 * 5), "nearby_blocks");
  EXPECT_EQ(header.action_dim, 3);
  EXPECT_EQ(header.PartNameOf(7), "finger_opening");
  EXPECT_EQ(header.PartNameOf(8), "blocks");
  EXPECT_NE(header.generator.find("num_blocks=5"), std::string::npos);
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

TEST(BlockStackCollectorTest, ContinuedTowersStartPrestackedAndEndTwoPlacementsTaller) {
  // The reference's data: one tower per episode, 0..2 blocks already on the base, 2 placed.
  BlockStackCollectOptions options = Small(12, 1);
  options.placements = 2;
  ASSERT_TRUE(ValidateBlockStackCollectOptions(options).ok());
  auto env = envs::BlockStackEnv::Create(BlockStackCollectEnvOptions(options)).value();
  const int blocks_at = env->observation_spec().Find("blocks")->offset;
  std::vector<int> start_heights, end_scores;
  int built = 0;
  for (int64_t i = 0; i < options.num_episodes; ++i) {
    const BlockStackEpisodeResult r = RunBlockStackEpisode(options, i, *env);
    // The first observation shows the pre-stacked tower.
    std::vector<envs::BlockCentre> first;
    for (int b = 0; b < env->num_blocks(); ++b) {
      first.push_back({r.episode.observations[blocks_at + 3 * b + 1],
                       r.episode.observations[blocks_at + 3 * b + 2]});
    }
    const int prestacked = envs::ComputeTowerState(first, env->tolerances()).stacked_blocks;
    start_heights.push_back(prestacked);
    EXPECT_GE(prestacked, 0);
    EXPECT_LE(prestacked, 2);
    if (r.towers_built == 1) {
      ++built;
      // Both placed blocks were grasped: the counted height is the whole tower's.
      EXPECT_NEAR(env->stacked_blocks(), prestacked + 2, 0.1) << "episode " << i;
    }
    end_scores.push_back(static_cast<int>(std::lround(env->stacked_blocks())));
  }
  EXPECT_GE(built, 9) << "of 12";
  // Every prefix length occurs, so towers end 3, 4 and 5 tall.
  for (int k = 0; k <= 2; ++k)
    EXPECT_NE(std::count(start_heights.begin(), start_heights.end(), k), 0) << k;
  EXPECT_NE(std::count(end_scores.begin(), end_scores.end(), 4), 0);
  // A scene too small for the tower is refused, naming the counts.
  options.env.num_blocks = 4;
  const Status too_small = ValidateBlockStackCollectOptions(options);
  EXPECT_FALSE(too_small.ok());
  EXPECT_NE(too_small.message().find("needs 1 + prestacked_max + placements = 5"),
            std::string::npos)
      << too_small.ToString();
}

TEST(BlockStackCollectorTest, NearestFirstBuildsOnTheBlockNearestTheGripperFromTheNearestBlocks) {
  BlockStackCollectOptions options = Small(12, 1);
  options.placements = 2;
  options.nearest_first = true;
  ASSERT_TRUE(ValidateBlockStackCollectOptions(options).ok());
  auto env = envs::BlockStackEnv::Create(BlockStackCollectEnvOptions(options)).value();
  const int blocks_at = env->observation_spec().Find("blocks")->offset;
  const int gripper_at = env->observation_spec().Find("gripper_position")->offset;
  const int dim = env->observation_spec().dim;
  const int n = env->num_blocks();
  const double size = env->tolerances().block_size;
  // margin 0: the nearest; margin 1 m: every block ties, and a tie goes to the lowest y.
  const auto check = [&](double margin) {
    options.nearest_tie_margin = margin;
    const bool leftmost = margin > 0.0;
    int checked = 0;
    for (int64_t i = 0; i < options.num_episodes; ++i) {
      const BlockStackEpisodeResult r = RunBlockStackEpisode(options, i, *env);
      if (r.towers_built != 1) continue;
      const std::vector<float>& obs = r.episode.observations;
      const size_t last = obs.size() - dim;
      const auto y = [&](size_t at, int b) { return obs[at + blocks_at + 3 * b + 1]; };
      const auto z = [&](size_t at, int b) { return obs[at + blocks_at + 3 * b + 2]; };
      // The base: nearest the gripper's start (the lowest of its tower: the prestacked blocks
      // stand on it, as near).
      int base = 0;
      for (int b = 1; b < n; ++b) {
        const double d = leftmost ? y(0, b) : std::abs(y(0, b) - obs[gripper_at]);
        const double best = leftmost ? y(0, base) : std::abs(y(0, base) - obs[gripper_at]);
        if (d < best - 1e-4 || (d < best + 1e-4 && z(0, b) < z(0, base))) base = b;
      }
      // The two blocks on top of the finished tower ...
      std::vector<int> tower;
      for (int b = 0; b < n; ++b) {
        if (std::abs(y(last, b) - y(last, base)) < 0.5 * size) tower.push_back(b);
      }
      std::sort(tower.begin(), tower.end(), [&](int a, int b) { return z(last, a) < z(last, b); });
      ASSERT_GE(tower.size(), 3u) << "episode " << i;
      EXPECT_EQ(tower.front(), base) << "episode " << i;
      // ... were the two blocks on the table nearest the base at the start (not prestacked:
      // those stand above the table).
      std::vector<int> table;
      for (int b = 0; b < n; ++b) {
        if (b != base && z(0, b) < z(0, base) + 0.5 * size) table.push_back(b);
      }
      std::sort(table.begin(), table.end(), [&](int a, int b) {
        if (leftmost) return y(0, a) < y(0, b);
        return std::abs(y(0, a) - y(0, base)) < std::abs(y(0, b) - y(0, base));
      });
      ASSERT_GE(table.size(), 2u);
      const std::vector<int> placed(tower.end() - 2, tower.end());
      EXPECT_TRUE((placed == std::vector<int>{table[0], table[1]})) << "episode " << i;
      ++checked;
    }
    EXPECT_GE(checked, 9) << "of 12 built, margin " << margin;
  };
  check(0.0);
  check(1.0);
  // The choice belongs to a continued tower.
  options.placements = 0;
  const Status refused = ValidateBlockStackCollectOptions(options);
  EXPECT_FALSE(refused.ok());
  EXPECT_NE(refused.message().find("nearest_first"), std::string::npos) << refused.ToString();
}

TEST(BlockStackCollectorTest, TheNearestFirstSettingsRoundTripAndStayUnsetByDefault) {
  // Unset by default, so a default config's text (and fingerprint) does not change.
  BlockStackCollectOptions options = Small(4, 1);
  options.placements = 2;
  proto::BlockStackCollectConfig c = BlockStackCollectConfigFromOptions(options, "x.spirlds");
  EXPECT_FALSE(c.nearest_first());
  EXPECT_FALSE(c.has_nearest_tie_margin());
  options.nearest_first = true;
  options.nearest_tie_margin = 0.03;
  c = BlockStackCollectConfigFromOptions(options, "x.spirlds");
  auto back = BlockStackCollectOptionsFromConfig(c);
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_TRUE(back->nearest_first);
  EXPECT_DOUBLE_EQ(back->nearest_tie_margin, 0.03);
  // A margin outside [0, 1] m is refused, naming it.
  c.set_nearest_tie_margin(-0.1);
  back = BlockStackCollectOptionsFromConfig(c);
  ASSERT_FALSE(back.ok());
  EXPECT_NE(back.status().message().find("nearest_tie_margin"), std::string::npos);
}

TEST(BlockStackCollectorTest, CleanActionsLabelTheSameEpisodesWithThePolicysIntent) {
  BlockStackCollectOptions options = Small(4, 1);
  options.placements = 2;
  const std::vector<dataset::Episode> executed = Collect(options);
  options.record_clean_actions = true;
  const std::vector<dataset::Episode> clean = Collect(options);
  ASSERT_EQ(executed.size(), clean.size());
  double sum_sq = 0.0;
  int64_t n = 0;
  for (size_t e = 0; e < clean.size(); ++e) {
    // The same states and rewards: only the recorded actions change.
    ASSERT_EQ(executed[e].observations, clean[e].observations) << "episode " << e;
    ASSERT_EQ(executed[e].rewards, clean[e].rewards) << "episode " << e;
    ASSERT_EQ(executed[e].actions.size(), clean[e].actions.size());
    for (size_t i = 0; i < clean[e].actions.size(); ++i) {
      ASSERT_GE(clean[e].actions[i], -1.0f);
      ASSERT_LE(clean[e].actions[i], 1.0f);
      if (std::abs(executed[e].actions[i]) < 0.999f) {  // the noise, where it was not clipped
        const double d = executed[e].actions[i] - clean[e].actions[i];
        sum_sq += d * d;
        ++n;
      }
    }
  }
  ASSERT_GT(n, 1000);
  EXPECT_NEAR(std::sqrt(sum_sq / n), options.policy.action_noise, 0.01);
  // Without noise the intent is what was executed.
  options.policy.action_noise = 0.0;
  const std::vector<dataset::Episode> quiet_clean = Collect(options);
  options.record_clean_actions = false;
  const std::vector<dataset::Episode> quiet = Collect(options);
  ASSERT_EQ(quiet.size(), quiet_clean.size());
  for (size_t e = 0; e < quiet.size(); ++e) EXPECT_EQ(quiet[e].actions, quiet_clean[e].actions);
}

TEST(BlockStackCollectorTest, OutputDoesNotDependOnTheNumberOfWorkers) {
  const std::vector<dataset::Episode> one = Collect(Small(18, 1));
  const std::vector<dataset::Episode> two = Collect(Small(18, 2));
  ASSERT_EQ(one.size(), 18u);
  ASSERT_EQ(two.size(), 18u);
  for (size_t k = 0; k < one.size(); ++k) {
    EXPECT_EQ(one[k].seed, two[k].seed) << k;
    EXPECT_EQ(one[k].observations, two[k].observations) << k;
    EXPECT_EQ(one[k].actions, two[k].actions) << k;
  }
  EXPECT_NE(one[0].observations, one[1].observations);
}

TEST(BlockStackCollectorTest, RejectsInvalidOptionsNamingTheField) {
  BlockStackCollectOptions options = Small(1, 1);
  options.min_tower_height = 1;
  const Status s = ValidateBlockStackCollectOptions(options);
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("min_tower_height"), std::string::npos);
  options = Small(0, 1);
  EXPECT_FALSE(ValidateBlockStackCollectOptions(options).ok());
  options = Small(1, 1);
  options.policy.action_noise = -0.1;
  EXPECT_FALSE(
      CollectBlockStackEpisodes(options, [](const dataset::Episode&) { return OkStatus(); }).ok());
  options = Small(1, 1);
  options.policy.via_point_offset = 1.5;
  const Status via = ValidateBlockStackCollectOptions(options);
  EXPECT_FALSE(via.ok());
  EXPECT_NE(via.message().find("via_point_offset"), std::string::npos) << via.ToString();
}

using ::spirl::testing_support::RunShellCommand;

TEST(BlockStackCollectorTest, CollectCommandWritesTheDatasetAndReportsTheTowerSuccessRate) {
  if (!std::filesystem::exists(SPIRL_BINARY)) GTEST_SKIP() << "spirl binary not built";
  auto dir = io::TempDirectory::Create("spirl_block_cli_");
  ASSERT_TRUE(dir.ok());
  const std::string data = dir->File("b.spirlds");
  std::string out;
  ASSERT_EQ(RunShellCommand(std::string(SPIRL_BINARY) + " collect --domain block_stack " +
                                SPIRL_SOURCE_DIR +
                                "/deploy/configs/block_stack/block_stack_collect.pbtxt -n 4 -o " +
                                data + " 2>/dev/null",
                            &out),
            0);
  EXPECT_NE(out.find("\"episodes\":4,"), std::string::npos) << out;
  EXPECT_NE(out.find("\"tower_success_rate\":"), std::string::npos) << out;
  EXPECT_TRUE(std::filesystem::exists(data));
  // `spirl dataset info` reports the towers' heights; the default config's towers are
  // continued, so none ends lower than its two placements.
  std::string info;
  ASSERT_EQ(RunShellCommand(std::string(SPIRL_BINARY) + " dataset info " + data + " --json", &info),
            0);
  EXPECT_NE(info.find("\"tower_heights\":{\"start\":{"), std::string::npos) << info;
  EXPECT_EQ(info.find("\"end\":{\"0\""), std::string::npos) << info;
  std::string refused;
  EXPECT_EQ(RunShellCommand(std::string(SPIRL_BINARY) +
                                " collect --domain block_stack --rows 9 -n 1 -o " + data + " 2>&1",
                            &refused),
            2);
  EXPECT_NE(refused.find("--rows is a maze flag"), std::string::npos) << refused;
}

}  // namespace
}  // namespace spirl::collect
