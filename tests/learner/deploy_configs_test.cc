// Every example config in deploy/configs (and its domain subfolders, e.g. block_stack/)
// parses strictly and validates, so the files users copy from never drift from the schemas.
// A config in a domain subfolder is validated for that domain.

#include <gtest/gtest.h>

#include <filesystem>

#include "common/config/service_config.h"
#include "common/config/text_config.h"
#include "common/config/train_config.h"
#include "learner/pretrain/pretrain_config.h"
#include "proto/block_stack.pb.h"
#include "proto/kitchen.pb.h"
#include "proto/maze.pb.h"
#include "proto/sac.pb.h"
#include "proto/skill_model.pb.h"

namespace spirl {
namespace {

TEST(DeployConfigsTest, EveryExampleConfigParsesAndValidates) {
  const std::filesystem::path dir = std::filesystem::path(SPIRL_SOURCE_DIR) / "deploy" / "configs";
  int checked = 0, block_stack = 0, kitchen = 0;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(dir)) {
    if (entry.path().extension() != ".pbtxt") continue;
    const std::string name = entry.path().filename().string();
    const std::string path = entry.path().string();
    // Top-level configs are the maze's; a subfolder names its domain.
    const std::string folder = entry.path().parent_path().filename().string();
    const std::string domain = entry.path().parent_path() == dir ? "maze" : folder;
    SCOPED_TRACE(std::filesystem::relative(entry.path(), dir).string());
    if (domain != "maze" && domain != "block_stack" && domain != "kitchen") {
      ADD_FAILURE() << "unknown domain folder " << folder;
      continue;
    }
    if (domain == "block_stack") ++block_stack;
    if (domain == "kitchen") ++kitchen;
    if (name.starts_with("pretrain_")) {
      auto c = config::LoadTextConfig<proto::PretrainConfig>(path);
      ASSERT_TRUE(c.ok()) << c.status().ToString();
      Status valid = learner::ValidatePretrainConfig(&*c, domain);
      EXPECT_TRUE(valid.ok()) << valid.ToString();
    } else if (name.starts_with("train_")) {
      auto c = config::LoadTextConfig<proto::TrainConfig>(path);
      ASSERT_TRUE(c.ok()) << c.status().ToString();
      Status valid = config::ValidateTrainConfig(&*c);
      EXPECT_TRUE(valid.ok()) << valid.ToString();
      auto train_domain = config::TrainDomain(*c);
      ASSERT_TRUE(train_domain.ok()) << train_domain.status().ToString();
      EXPECT_EQ(*train_domain, domain) << "a train config's task must be its folder's domain";
    } else if (name.starts_with("service_")) {
      auto c = config::LoadServiceConfig(path);
      EXPECT_TRUE(c.ok()) << c.status().ToString();
    } else if (domain == "maze" && name.starts_with("maze_collect")) {
      EXPECT_TRUE(config::LoadTextConfig<proto::MazeCollectConfig>(path).ok());
    } else if (domain == "block_stack" && name.starts_with("block_stack_collect")) {
      auto c = config::LoadTextConfig<proto::BlockStackCollectConfig>(path);
      EXPECT_TRUE(c.ok()) << c.status().ToString();
    } else if (domain == "kitchen" && name == "kitchen_collect.pbtxt") {
      auto c = config::LoadTextConfig<proto::KitchenCollectConfig>(path);
      EXPECT_TRUE(c.ok()) << c.status().ToString();
    } else if (domain == "maze" && name.ends_with("_env.pbtxt")) {
      EXPECT_TRUE(config::LoadTextConfig<proto::MazeEnvConfig>(path).ok());
    } else if (domain == "block_stack" && name.ends_with("_env.pbtxt")) {
      EXPECT_TRUE(config::LoadTextConfig<proto::BlockStackEnvConfig>(path).ok());
    } else {
      ADD_FAILURE() << "no schema known for " << name
                    << " (name it pretrain_*, train_*, service_*, *_env or <domain>_collect[_*])";
    }
    ++checked;
  }
  EXPECT_GE(checked, 12);
  EXPECT_GE(block_stack, 8) << "the block_stack/ configs must be found";
  EXPECT_GE(kitchen, 7) << "the kitchen/ configs must be found";
}

}  // namespace
}  // namespace spirl
