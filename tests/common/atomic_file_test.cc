#include "common/io/atomic_file.h"

#include <gtest/gtest.h>
#include <sys/stat.h>

#include <filesystem>
#include <string>

#include "common/io/temp_dir.h"

namespace spirl::io {
namespace {

TempDirectory MakeTempDir() {
  auto dir = TempDirectory::Create("atomic_file_test_", ::testing::TempDir());
  EXPECT_TRUE(dir.ok()) << dir.status().ToString();
  return std::move(dir).value();
}

int CountEntries(const std::string& dir) {
  int n = 0;
  for ([[maybe_unused]] const auto& entry : std::filesystem::directory_iterator(dir)) ++n;
  return n;
}

TEST(AtomicFileTest, WritesAndReadsBackBytesIncludingZeros) {
  TempDirectory dir = MakeTempDir();
  const std::string path = dir.File("data.bin");
  const std::string bytes("a\0b\xFFz", 5);
  ASSERT_TRUE(WriteFileAtomically(path, bytes).ok());
  StatusOr<std::string> read = ReadFile(path);
  ASSERT_TRUE(read.ok()) << read.status().ToString();
  EXPECT_EQ(*read, bytes);
}

TEST(AtomicFileTest, ReplacesExistingFileAndLeavesNoTemporaryFiles) {
  TempDirectory dir = MakeTempDir();
  const std::string path = dir.File("config.pbtxt");
  ASSERT_TRUE(WriteFileAtomically(path, "old contents that are longer").ok());
  ASSERT_TRUE(WriteFileAtomically(path, "new").ok());
  EXPECT_EQ(*ReadFile(path), "new");
  EXPECT_EQ(CountEntries(dir.path()), 1);
  struct stat st {};
  ASSERT_EQ(::stat(path.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0644u);
}

TEST(AtomicFileTest, WritesEmptyFile) {
  TempDirectory dir = MakeTempDir();
  const std::string path = dir.File("empty");
  ASSERT_TRUE(WriteFileAtomically(path, "").ok());
  EXPECT_EQ(*ReadFile(path), "");
}

TEST(AtomicFileTest, FailsWithPathAndErrnoTextWhenDirectoryIsMissing) {
  TempDirectory dir = MakeTempDir();
  const std::string path = dir.File("no/such/dir/file.bin");
  Status status = WriteFileAtomically(path, "x");
  EXPECT_EQ(status.code(), StatusCode::kNotFound);
  EXPECT_NE(status.message().find(path), std::string::npos) << status.message();
  EXPECT_NE(status.message().find("No such file or directory"), std::string::npos)
      << status.message();
}

TEST(AtomicFileTest, FailsWithoutTouchingTargetWhenTargetIsADirectory) {
  TempDirectory dir = MakeTempDir();
  const std::string path = dir.File("subdir");
  std::filesystem::create_directory(path);
  EXPECT_FALSE(WriteFileAtomically(path, "x").ok());
  EXPECT_TRUE(std::filesystem::is_directory(path));
  EXPECT_EQ(CountEntries(dir.path()), 1);  // the temporary file was cleaned up
}

TEST(AtomicFileTest, ReadFileReportsMissingFileAsNotFound) {
  TempDirectory dir = MakeTempDir();
  StatusOr<std::string> read = ReadFile(dir.File("missing.txt"));
  ASSERT_FALSE(read.ok());
  EXPECT_EQ(read.status().code(), StatusCode::kNotFound);
  EXPECT_NE(read.status().message().find("missing.txt"), std::string::npos);
}

TEST(AtomicFileTest, ReadFileRejectsDirectory) {
  TempDirectory dir = MakeTempDir();
  StatusOr<std::string> read = ReadFile(dir.path());
  ASSERT_FALSE(read.ok());
  EXPECT_NE(read.status().message().find("directory"), std::string::npos);
}

TEST(TempDirectoryTest, RemovesItselfAndItsContentsOnDestruction) {
  std::string path;
  {
    TempDirectory dir = MakeTempDir();
    path = dir.path();
    ASSERT_TRUE(WriteFileAtomically(dir.File("f"), "x").ok());
    std::filesystem::create_directory(dir.File("nested"));
    ASSERT_TRUE(WriteFileAtomically(dir.File("nested/g"), "y").ok());
    TempDirectory moved = std::move(dir);
    EXPECT_EQ(moved.path(), path);
    EXPECT_TRUE(std::filesystem::exists(path));
  }
  EXPECT_FALSE(std::filesystem::exists(path));
}

}  // namespace
}  // namespace spirl::io
