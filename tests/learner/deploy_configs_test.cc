// Every example config in deploy/configs parses strictly and validates, so the files users
// copy from never drift from the schemas.

#include <gtest/gtest.h>

#include <filesystem>

#include "common/config/text_config.h"
#include "learner/pretrain/pretrain_config.h"
#include "common/config/service_config.h"
#include "common/config/train_config.h"
#include "proto/maze.pb.h"
#include "proto/sac.pb.h"
#include "proto/skill_model.pb.h"

namespace spirl {
namespace {

TEST(DeployConfigsTest, EveryExampleConfigParsesAndValidates) {
  const std::filesystem::path dir = std::filesystem::path(SPIRL_SOURCE_DIR) / "deploy" / "configs";
  int checked = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.path().extension() != ".pbtxt") continue;
    const std::string name = entry.path().filename().string();
    const std::string path = entry.path().string();
    SCOPED_TRACE(name);
    if (name.starts_with("pretrain_")) {
      auto c = config::LoadTextConfig<proto::PretrainConfig>(path);
      ASSERT_TRUE(c.ok()) << c.status().ToString();
      EXPECT_TRUE(learner::ValidatePretrainConfig(&*c, "maze").ok());
    } else if (name.starts_with("train_")) {
      auto c = config::LoadTextConfig<proto::TrainConfig>(path);
      ASSERT_TRUE(c.ok()) << c.status().ToString();
      Status valid = config::ValidateTrainConfig(&*c);
      EXPECT_TRUE(valid.ok()) << valid.ToString();
    } else if (name.starts_with("service_")) {
      auto c = config::LoadServiceConfig(path);
      EXPECT_TRUE(c.ok()) << c.status().ToString();
    } else if (name == "maze_collect.pbtxt") {
      EXPECT_TRUE(config::LoadTextConfig<proto::MazeCollectConfig>(path).ok());
    } else if (name.ends_with("_env.pbtxt")) {
      EXPECT_TRUE(config::LoadTextConfig<proto::MazeEnvConfig>(path).ok());
    } else {
      ADD_FAILURE() << "no schema known for " << name << " (name it pretrain_*, train_*, service_*, *_env or maze_collect)";
    }
    ++checked;
  }
  EXPECT_GE(checked, 5);
}

}  // namespace
}  // namespace spirl
