// Block stacking end to end at toy scale: collect a few scripted episodes, pretrain a
// closed-loop skill model for a few steps, run SacTrainer (what `spirl train` runs) for a
// few hundred environment steps on a 6-block task (the data has 5), and find the stacked-blocks
// metric in metrics.csv; a model pretrained on blocks is refused for the maze. Plumbing only:
// nothing here has to learn.
#include <google/protobuf/text_format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "collect/block_stack/block_stack_collector.h"
#include "common/config/config_errors.h"
#include "common/config/train_config.h"
#include "common/dataset/dataset_writer.h"
#include "common/io/temp_dir.h"
#include "learner/pretrain/pretrainer.h"
#include "tests/shell_command.h"
#include "train/candidate_ranking.h"
#include "train/sac_trainer.h"

namespace spirl::train {
namespace {

using ::spirl::testing_support::RunShellCommand;

std::vector<std::string> SplitCsvLine(const std::string& line) {
  std::vector<std::string> cells;
  std::stringstream in(line);
  for (std::string cell; std::getline(in, cell, ',');) cells.push_back(cell);
  return cells;
}

class BlockStackSmokeTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    auto dir = io::TempDirectory::Create("spirl_block_smoke_");
    ASSERT_TRUE(dir.ok());
    dir_ = new io::TempDirectory(std::move(dir).value());
    collect::BlockStackCollectOptions collect;
    collect.num_episodes = 10;
    collect.num_workers = 1;
    collect.seed = 3;
    auto writer = dataset::DatasetWriter::Create(Data(), collect::BlockStackDatasetHeader(collect));
    ASSERT_TRUE(writer.ok()) << writer.status().ToString();
    auto summary = collect::CollectBlockStackEpisodes(
        collect, [&](const dataset::Episode& e) { return (*writer)->Append(e); });
    ASSERT_TRUE(summary.ok()) << summary.status().ToString();
    ASSERT_TRUE((*writer)->Close().ok());
  }
  static void TearDownTestSuite() { delete dir_; }

  static std::string Data() { return dir_->File("blocks.spirlds"); }

  // A tiny closed-loop skill model on the domain's default parts (the gripper and the
  // nearby_blocks view), as pretrain_block_stack.pbtxt.
  static proto::PretrainConfig SmallPretrain(const std::string& run) {
    proto::PretrainConfig c;
    c.set_dataset(Data());
    c.mutable_run()->set_run_dir(dir_->File(run));
    c.mutable_run()->set_log_level("warn");
    proto::SkillModelConfig* m = c.mutable_model();
    m->set_decoder(proto::SkillModelConfig::CLOSED_LOOP);
    m->set_hidden(32);
    m->set_closed_loop_layers(2);
    m->set_prior_layers(2);
    c.set_beta(1e-4f);
    c.set_validation_fraction(0.3f);  // 3 of the 10 episodes
    c.set_steps(40);
    c.set_batch_size(16);
    c.set_log_every(20);
    c.set_validation_every(40);
    c.set_validation_batches(2);
    c.set_checkpoint_every(40);
    return c;
  }

  static io::TempDirectory* dir_;
};
io::TempDirectory* BlockStackSmokeTest::dir_ = nullptr;

TEST_F(BlockStackSmokeTest, PretrainingRefusesAPriorPartTheDatasetLacksNamingIt) {
  proto::PretrainConfig c = SmallPretrain("bad_parts");
  c.mutable_model()->clear_prior_obs_parts();
  c.mutable_model()->add_prior_obs_parts("walls");  // a maze part
  auto trainer = learner::Pretrainer::Create(c, false);
  ASSERT_FALSE(trainer.ok());
  const std::string message = trainer.status().ToString();
  EXPECT_NE(message.find("prior_obs_parts"), std::string::npos) << message;
  EXPECT_NE(message.find("'walls'"), std::string::npos) << message;
  EXPECT_NE(message.find("gripper_position"), std::string::npos)
      << "should list the dataset's parts: " << message;
}

// `spirl skill-replay` restarts dataset episodes from their first state: the recorded actions
// rebuild the data's towers; a closed-loop model is refused, by name.
TEST_F(BlockStackSmokeTest, SkillReplayRebuildsTheDatasTowersFromTheirFirstState) {
  proto::PretrainConfig c = SmallPretrain("open_loop_skills");
  c.mutable_model()->set_decoder(proto::SkillModelConfig::OPEN_LOOP);
  c.mutable_model()->set_prior(proto::SkillModelConfig::GMM);  // the per-component errors too
  c.mutable_model()->set_gmm_components(3);
  auto pretrainer = learner::Pretrainer::Create(c, false);
  ASSERT_TRUE(pretrainer.ok()) << pretrainer.status().ToString();
  ASSERT_TRUE((*pretrainer)->Run().ok());
  std::string out;
  ASSERT_EQ(RunShellCommand(std::string(SPIRL_BINARY) + " skill-replay " + Data() + " " +
                                dir_->File("open_loop_skills") + " --episodes 4 --chunks-csv " +
                                dir_->File("chunks.csv") + " 2>/dev/null",
                            &out),
            0)
      << out;
  const size_t at = out.find("\"recorded\":{\"stacked_blocks\":");
  ASSERT_NE(at, std::string::npos) << out;
  const double recorded = std::stod(out.substr(at + 29));
  EXPECT_GE(recorded, 1.0) << "the recorded actions should rebuild the data's towers: " << out;
  EXPECT_NE(out.find("\"posterior\":{\"stacked_blocks\":"), std::string::npos) << out;
  EXPECT_NE(out.find("\"prior_mode\":{\"stacked_blocks\":"), std::string::npos) << out;
  // The offline choice errors: the best component is at most the mode's error (the mode is one
  // of the candidates), and the posterior, which sees the actions, decodes closer than the
  // prior's mode.
  const size_t chunks_at = out.find("\"chunk_action_mse\":{");
  ASSERT_NE(chunks_at, std::string::npos) << out;
  const std::string chunks = out.substr(chunks_at);
  auto value_after = [&](const std::string& key) {
    const size_t k = chunks.find(key);
    EXPECT_NE(k, std::string::npos) << key << " missing: " << out;
    return k == std::string::npos ? std::nan("") : std::stod(chunks.substr(k + key.size()));
  };
  const double posterior_mse = value_after("\"posterior\":");
  const double mode_mse = value_after("\"prior_mode\":");
  const double best_mse = value_after("\"prior_best_component\":");
  EXPECT_GT(posterior_mse, 0.0) << out;
  EXPECT_LE(best_mse, mode_mse) << out;
  EXPECT_LT(posterior_mse, mode_mse) << out;
  // One CSV row per chunk of the 4 episodes, each row's best component at most its mode.
  std::ifstream csv(dir_->File("chunks.csv"));
  std::string line;
  ASSERT_TRUE(std::getline(csv, line));
  EXPECT_EQ(line.rfind("episode,start,", 0), 0u) << line;
  int rows = 0;
  while (std::getline(csv, line)) {
    std::vector<double> v;
    std::stringstream fields(line);
    for (std::string f; std::getline(fields, f, ',');) v.push_back(std::stod(f));
    ASSERT_EQ(v.size(), 10u) << line;
    EXPECT_LE(v[8], v[7]) << line;
    ++rows;
  }
  const size_t chunks_at_count = chunks.find("\"chunks\":");
  ASSERT_NE(chunks_at_count, std::string::npos) << out;
  EXPECT_EQ(rows, std::stoi(chunks.substr(chunks_at_count + 9))) << out;
  EXPECT_GT(rows, 4);
  // --squash: the posterior's skills executed as a tanh-squashed policy executes them decode
  // differently from the skills themselves; an unknown squash is refused.
  out.clear();
  ASSERT_EQ(RunShellCommand(std::string(SPIRL_BINARY) + " skill-replay " + Data() + " " +
                                dir_->File("open_loop_skills") +
                                " --episodes 4 --squash tanh --skill-scale 2 2>/dev/null",
                            &out),
            0)
      << out;
  const size_t squashed_at = out.find("\"chunk_action_mse\":{");
  ASSERT_NE(squashed_at, std::string::npos) << out;
  const std::string squashed = out.substr(squashed_at);
  const size_t p = squashed.find("\"posterior\":");
  ASSERT_NE(p, std::string::npos) << out;
  EXPECT_NE(std::stod(squashed.substr(p + 12)), posterior_mse) << out;
  EXPECT_NE(out.find("\"squash\":\"tanh\""), std::string::npos) << out;
  out.clear();
  EXPECT_NE(RunShellCommand(std::string(SPIRL_BINARY) + " skill-replay " + Data() + " " +
                                dir_->File("open_loop_skills") + " --squash cubic 2>&1",
                            &out),
            0);
  EXPECT_NE(out.find("cubic"), std::string::npos) << out;
  out.clear();
  auto closed = learner::Pretrainer::Create(SmallPretrain("closed_loop_skills"), false);
  ASSERT_TRUE(closed.ok() && (*closed)->Run().ok());
  EXPECT_EQ(RunShellCommand(std::string(SPIRL_BINARY) + " skill-replay " + Data() + " " +
                                dir_->File("closed_loop_skills") + " 2>&1",
                            &out),
            2);
  EXPECT_NE(out.find("open-loop"), std::string::npos) << out;
}

// `spirl skill-range` prints SKILL_SQUASH_BOX's box as agent config lines that parse and
// resolve, one interval per latent dimension, that widen with --margin and --coverage; for
// open- and closed-loop models. `spirl skill-replay --squash box` executes skills through it
// and refuses a box of the wrong size.
TEST_F(BlockStackSmokeTest, SkillRangePrintsAPasteableBoxThatSkillReplayExecutes) {
  proto::PretrainConfig c = SmallPretrain("range_open_loop");
  c.mutable_model()->set_decoder(proto::SkillModelConfig::OPEN_LOOP);
  auto open_loop = learner::Pretrainer::Create(c, false);
  ASSERT_TRUE(open_loop.ok() && (*open_loop)->Run().ok());
  ASSERT_TRUE(
      learner::Pretrainer::Create(SmallPretrain("range_closed_loop"), false).value()->Run().ok());
  const int nz = static_cast<int>((*open_loop)->config().model().latent_dim());
  auto box_of = [&](const std::string& model, const std::string& flags) {
    std::string out;
    EXPECT_EQ(RunShellCommand(std::string(SPIRL_BINARY) + " skill-range " + dir_->File(model) +
                                  " --windows 300 " + flags + " 2>/dev/null",
                              &out),
              0)
        << out;
    proto::SacAgentConfig agent;
    EXPECT_TRUE(google::protobuf::TextFormat::ParseFromString(out, &agent)) << out;
    EXPECT_EQ(agent.skill_squash(), proto::SKILL_SQUASH_BOX) << out;
    EXPECT_EQ(agent.skill_low_size(), nz) << out;
    EXPECT_EQ(agent.skill_high_size(), nz) << out;
    agent.set_method(proto::SPIRL);
    config::ConfigErrors errors;
    config::ResolveSacAgentConfig(&agent, errors);
    EXPECT_TRUE(errors.ok()) << errors.ToStatus().ToString();
    return agent;
  };
  for (const std::string model : {"range_open_loop", "range_closed_loop"}) {
    const proto::SacAgentConfig narrow = box_of(model, "--coverage 0.5 --margin 1");
    const proto::SacAgentConfig wide = box_of(model, "--coverage 0.99 --margin 3");
    double narrow_width = 0.0, wide_width = 0.0;
    for (int d = 0; d < narrow.skill_low_size() && d < wide.skill_low_size(); ++d) {
      narrow_width += narrow.skill_high(d) - narrow.skill_low(d);
      wide_width += wide.skill_high(d) - wide.skill_low(d);
    }
    EXPECT_GT(wide_width, 2.0 * narrow_width) << model;
  }
  // --dataset other than the model's own: the file must exist.
  std::string out;
  EXPECT_NE(
      RunShellCommand(std::string(SPIRL_BINARY) + " skill-range " + dir_->File("range_open_loop") +
                          " --dataset " + dir_->File("missing.spirlds") + " 2>&1",
                      &out),
      0);
  EXPECT_NE(out.find("missing.spirlds"), std::string::npos) << out;
  // skill-replay executes through the box; a box of the wrong size is refused by name.
  const proto::SacAgentConfig box = box_of("range_open_loop", "");
  std::string low, high;
  for (int d = 0; d < box.skill_low_size(); ++d) {
    low += (d ? "," : "") + std::to_string(box.skill_low(d));
    high += (d ? "," : "") + std::to_string(box.skill_high(d));
  }
  const std::string replay = std::string(SPIRL_BINARY) + " skill-replay " + Data() + " " +
                             dir_->File("range_open_loop") + " --episodes 2 --squash box";
  out.clear();
  ASSERT_EQ(RunShellCommand(
                replay + " --skill-low=" + low + " --skill-high=" + high + " 2>/dev/null", &out),
            0)
      << out;
  EXPECT_NE(out.find("\"squash\":\"box\""), std::string::npos) << out;
  out.clear();
  EXPECT_EQ(RunShellCommand(replay + " --skill-low=0,0 --skill-high=1,1 2>&1", &out), 2);
  EXPECT_NE(out.find("--skill-low"), std::string::npos) << out;
  out.clear();
  EXPECT_EQ(RunShellCommand(replay + " 2>&1", &out), 2);
  EXPECT_NE(out.find("--skill-low"), std::string::npos) << out;
}

TEST_F(BlockStackSmokeTest, ClosedLoopPretrainingThenSacTrainerLogsStackedBlocks) {
  {
    auto pretrainer = learner::Pretrainer::Create(SmallPretrain("skills"), false);
    ASSERT_TRUE(pretrainer.ok()) << pretrainer.status().ToString();
    EXPECT_EQ((*pretrainer)->data().domain(), "block_stack");
    // The domain's defaults: block-count-independent inputs only, never "blocks".
    const std::vector<std::string> expected = {"gripper_position", "gripper_velocity",
                                               "gripper_angle", "finger_opening", "nearby_blocks"};
    const proto::SkillModelConfig& m = (*pretrainer)->config().model();
    EXPECT_EQ(std::vector<std::string>(m.prior_obs_parts().begin(), m.prior_obs_parts().end()),
              expected);
    EXPECT_EQ(std::vector<std::string>(m.decoder_obs_parts().begin(), m.decoder_obs_parts().end()),
              expected);
    auto losses = (*pretrainer)->Run();
    ASSERT_TRUE(losses.ok()) << losses.status().ToString();
    EXPECT_TRUE(std::isfinite(losses->total));
  }
  proto::TrainConfig c;
  c.set_skill_model(dir_->File("skills"));
  c.mutable_run()->set_run_dir(dir_->File("train"));
  c.mutable_run()->set_seed(2);
  c.mutable_run()->set_log_level("warn");
  c.mutable_block_stack()->set_num_blocks(6);  // more blocks than the data's 5
  c.mutable_block_stack()->set_episode_length(100);
  c.mutable_agent()->set_method(proto::SPIRL);
  c.mutable_agent()->set_target_divergence(5.0f);
  c.mutable_agent()->set_batch_size(16);
  c.mutable_agent()->add_critic_hidden(32);
  c.mutable_agent()->add_critic_hidden(32);
  c.set_warmup_transitions(20);
  c.set_env_steps(300);
  c.set_eval_every(300);
  c.set_eval_episodes(1);
  c.set_checkpoint_every(1000000);
  auto trainer = SacTrainer::Create(c);
  ASSERT_TRUE(trainer.ok()) << trainer.status().ToString();
  // The policy sees the 6 blocks beside the gripper (the default extras of the domain).
  ASSERT_EQ((*trainer)->config().agent().policy_extra_obs_parts_size(), 1);
  EXPECT_EQ((*trainer)->config().agent().policy_extra_obs_parts(0), "blocks");
  auto result = (*trainer)->Run();
  ASSERT_TRUE(result.ok()) << result.status().ToString();
  EXPECT_GE((*trainer)->env_steps(), 300);
  EXPECT_GT((*trainer)->updates(), 0);
  EXPECT_GE(result->mean_score, 0.0);
  EXPECT_LE(result->mean_score, 5.0);  // 6 blocks: at most 5 stacked on the first

  std::ifstream csv(dir_->File("train/metrics.csv"));
  ASSERT_TRUE(csv.good());
  std::string header_line, last_line;
  std::getline(csv, header_line);
  int rows = 0;
  for (std::string line; std::getline(csv, line);) {
    if (!line.empty()) last_line = line, ++rows;
  }
  const std::vector<std::string> header = SplitCsvLine(header_line);
  const auto column = std::find(header.begin(), header.end(), "stacked_blocks");
  ASSERT_NE(column, header.end()) << header_line;
  EXPECT_NE(std::find(header.begin(), header.end(), "stacked_blocks_stochastic"), header.end())
      << header_line;
  EXPECT_NE(std::find(header.begin(), header.end(), "success_rate"), header.end()) << header_line;
  EXPECT_EQ(rows, 2);  // evaluations at 0 and at the budget
  const std::vector<std::string> last = SplitCsvLine(last_line);
  ASSERT_EQ(last.size(), header.size()) << last_line;
  const double stacked = std::stod(last[column - header.begin()]);
  EXPECT_DOUBLE_EQ(stacked, result->mean_score);

  // The trained run's critics rank candidates rolled out in copies of its scene: 100-step
  // episodes of H = 10 give decisions 0 and 5 with every = 5, each with its candidates, and
  // the same call gives the same numbers.
  CandidateRankingOptions ranking;
  ranking.episodes = 1;
  ranking.candidates = 3;
  ranking.every = 5;
  ranking.rollouts = 2;
  auto ranked = RankCandidates(dir_->File("train"), "", ranking);
  ASSERT_TRUE(ranked.ok()) << ranked.status().ToString();
  ASSERT_EQ(ranked->size(), 2u);
  EXPECT_EQ((*ranked)[1].decision, 5);
  EXPECT_EQ((*ranked)[1].step, 50);
  for (const RankedDecision& d : *ranked) {
    ASSERT_EQ(d.candidates.size(), 3u);
    for (const RankedCandidate& c : d.candidates) {
      EXPECT_TRUE(std::isfinite(c.q_min) && std::isfinite(c.soft_return));
      EXPECT_GE(c.soft_return_std, 0.0);
      EXPECT_GE(c.score, 0.0);
      EXPECT_LE(c.score, 5.0);
    }
  }
  auto again = RankCandidates(dir_->File("train"), "", ranking);
  ASSERT_TRUE(again.ok());
  EXPECT_EQ((*again)[1].candidates[2].soft_return, (*ranked)[1].candidates[2].soft_return);
  EXPECT_EQ((*again)[0].candidates[0].q_min, (*ranked)[0].candidates[0].q_min);

  // `spirl render-blocks --run` replays the trained policy on the run's own task (6 blocks,
  // 100 steps). Leak checks are off in the child: Mesa's unloaded GL driver leaks (.ci/run).
  if (std::filesystem::exists(SPIRL_BINARY)) {
    const std::string png = dir_->File("policy.png");
    std::string out;
    const int rc = RunShellCommand("ASAN_OPTIONS=detect_leaks=0 " + std::string(SPIRL_BINARY) +
                                       " render-blocks --run " + dir_->File("train") +
                                       " --frames 2 -o " + png + " 2>&1",
                                   &out);
    if (rc != 0 && out.find("EGL") != std::string::npos) {
      GTEST_LOG_(INFO) << "no off-screen GL here, render not checked: " << out;
    } else {
      ASSERT_EQ(rc, 0) << out;
      EXPECT_NE(out.find("deterministic policy episode of 100 steps"), std::string::npos) << out;
      std::ifstream picture(png, std::ios::binary);
      char signature[8] = {};
      picture.read(signature, 8);
      EXPECT_EQ(std::string(signature + 1, 3), "PNG") << png;
    }
    // A run directory without a trained agent is refused, naming the file.
    std::string refused;
    EXPECT_NE(RunShellCommand(std::string(SPIRL_BINARY) + " render-blocks --run " +
                                  dir_->File("skills") + " -o " + dir_->File("none.png") + " 2>&1",
                              &refused),
              0);
    EXPECT_NE(refused.find("config.pbtxt"), std::string::npos) << refused;
  }

  // The block-stacking skill model cannot drive the maze: refused, naming both domains.
  proto::TrainConfig maze;
  maze.set_skill_model(dir_->File("skills"));
  maze.mutable_run()->set_run_dir(dir_->File("maze_train"));
  maze.mutable_env()->set_layout("demo");
  auto refused = SacTrainer::Create(maze);
  ASSERT_EQ(refused.status().code(), StatusCode::kInvalidArgument) << refused.status().ToString();
  EXPECT_NE(refused.status().message().find("\"block_stack\""), std::string::npos)
      << refused.status().ToString();
  EXPECT_NE(refused.status().message().find("\"maze\""), std::string::npos)
      << refused.status().ToString();
}

}  // namespace
}  // namespace spirl::train
