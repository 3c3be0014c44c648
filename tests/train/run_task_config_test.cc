#include "train/run_task_config.h"

#include <gtest/gtest.h>

#include "common/io/atomic_file.h"
#include "common/io/temp_dir.h"

namespace spirl::train {
namespace {

TEST(RunTaskConfigTest, AServiceRunsTaskIsItsTrainSectionAndATrainConfigComesFirst) {
  auto dir = io::TempDirectory::Create();
  ASSERT_TRUE(dir.ok());
  const std::string service = dir->File("service_config.pbtxt");
  ASSERT_TRUE(io::WriteFileAtomically(service, "train { env_steps: 1234 }\n").ok());
  EXPECT_EQ(RunConfigPath(dir->path()), service);
  auto from_service = LoadTrainConfigOf(service);
  ASSERT_TRUE(from_service.ok()) << from_service.status().ToString();
  EXPECT_EQ(from_service->env_steps(), 1234u);

  const std::string train = dir->File("config.pbtxt");
  ASSERT_TRUE(io::WriteFileAtomically(train, "env_steps: 99\n").ok());
  EXPECT_EQ(RunConfigPath(dir->path()), train);
  auto from_train = LoadTrainConfigOf(train);
  ASSERT_TRUE(from_train.ok());
  EXPECT_EQ(from_train->env_steps(), 99u);
}

TEST(RunTaskConfigTest, AFileThatIsNeitherNamesTheBadLineOfBothReadings) {
  auto dir = io::TempDirectory::Create();
  ASSERT_TRUE(dir.ok());
  const std::string bad = dir->File("bad.pbtxt");
  ASSERT_TRUE(io::WriteFileAtomically(bad, "train {\n  bogus_field: 1\n}\n").ok());
  auto loaded = LoadTrainConfigOf(bad);
  ASSERT_FALSE(loaded.ok());
  EXPECT_EQ(loaded.status().code(), StatusCode::kInvalidArgument);
  const std::string& message = loaded.status().message();
  EXPECT_NE(message.find("bad.pbtxt:1:"), std::string::npos) << message;  // "train" as a field
  EXPECT_NE(message.find("bad.pbtxt:2:"), std::string::npos) << message;  // the bogus field
  EXPECT_NE(message.find("bogus_field"), std::string::npos) << message;
  // A ServiceConfig without a train section has no task.
  ASSERT_TRUE(io::WriteFileAtomically(bad, "replay { sampler: \"uniform\" }\n").ok());
  auto no_train = LoadTrainConfigOf(bad);
  ASSERT_FALSE(no_train.ok());
  EXPECT_NE(no_train.status().message().find("has no train section"), std::string::npos)
      << no_train.status().message();
}

}  // namespace
}  // namespace spirl::train
