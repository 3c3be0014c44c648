// Writer/reader tests for the offline dataset format: round trips, crash safety, and
// detection of truncation and corruption with byte offsets.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "common/dataset/dataset_codec.h"
#include "common/dataset/dataset_header.h"
#include "common/dataset/dataset_reader.h"
#include "common/dataset/dataset_writer.h"
#include "common/dataset/episode.h"
#include "common/dataset/load_dataset.h"
#include "common/io/atomic_file.h"
#include "common/io/little_endian.h"
#include "common/io/record_file.h"
#include "common/io/temp_dir.h"

namespace spirl::dataset {
namespace {

using ::testing::HasSubstr;

constexpr int kObsDim = 3;
constexpr int kActionDim = 2;

io::TempDirectory MakeTempDir() {
  auto dir = io::TempDirectory::Create("dataset_test_", ::testing::TempDir());
  EXPECT_TRUE(dir.ok()) << dir.status().ToString();
  return std::move(dir).value();
}

DatasetHeader MakeHeader() {
  DatasetHeader header;
  header.domain = "maze";
  header.obs_dim = kObsDim;
  header.action_dim = kActionDim;
  header.obs_parts = {{"position", 0, 2}, {"layout", 2, 1}};
  header.generator = "spirl collect --seed 7";
  return header;
}

Episode MakeEpisode(int index, int length) {
  Episode episode;
  episode.layout_id = 100 + index;
  episode.seed = 1000 + index;
  episode.success = index % 2 == 0;
  for (int t = 0; t < length; ++t) {
    for (int d = 0; d < kObsDim; ++d) episode.observations.push_back(index + 0.5f * t + 0.01f * d);
    for (int d = 0; d < kActionDim; ++d) episode.actions.push_back(-0.25f * t + d - index);
    episode.rewards.push_back(t == length - 1 ? 1.0f : 0.0f);
  }
  return episode;
}

void ExpectSameEpisode(const Episode& a, const Episode& b) {
  EXPECT_EQ(a.layout_id, b.layout_id);
  EXPECT_EQ(a.seed, b.seed);
  EXPECT_EQ(a.success, b.success);
  EXPECT_EQ(a.observations, b.observations);
  EXPECT_EQ(a.actions, b.actions);
  EXPECT_EQ(a.rewards, b.rewards);
}

// Writes `episodes` to `path`; returns the byte offset of each record (header first) and,
// as the last element, the file size.
std::vector<uint64_t> WriteDataset(const std::string& path, const std::vector<Episode>& episodes) {
  auto writer = DatasetWriter::Create(path, MakeHeader());
  EXPECT_TRUE(writer.ok()) << writer.status().ToString();
  std::vector<uint64_t> offsets = {io::kRecordMagicBytes, (*writer)->bytes_written()};
  for (const Episode& episode : episodes) {
    Status s = (*writer)->Append(episode);
    EXPECT_TRUE(s.ok()) << s.ToString();
    offsets.push_back((*writer)->bytes_written());
  }
  Status s = (*writer)->Close();
  EXPECT_TRUE(s.ok()) << s.ToString();
  return offsets;
}

std::vector<Episode> MakeEpisodes(int n) {
  std::vector<Episode> episodes;
  for (int i = 0; i < n; ++i) episodes.push_back(MakeEpisode(i, 1 + (i * 7) % 11));
  return episodes;
}

// Reads every episode until the end or an error; returns the final status.
Status ReadAll(const std::string& path, std::vector<Episode>* out) {
  SPIRL_ASSIGN_OR_RETURN(auto reader, DatasetReader::Open(path));
  Episode episode;
  while (true) {
    SPIRL_ASSIGN_OR_RETURN(bool more, reader->Next(&episode));
    if (!more) return OkStatus();
    out->push_back(episode);
  }
}

std::string ReadBytes(const std::string& path) {
  auto bytes = io::ReadFile(path);
  EXPECT_TRUE(bytes.ok()) << bytes.status().ToString();
  return bytes.ok() ? *bytes : "";
}

// A plain (not fsynced) write: the corruption tests write thousands of files.
void WriteBytes(const std::string& path, std::string_view bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  ASSERT_TRUE(out.good()) << path;
}

TEST(DatasetWriterTest, RoundTripsHeaderAndEpisodesExactly) {
  io::TempDirectory dir = MakeTempDir();
  const std::string path = dir.File("maze.spirlds");
  const std::vector<Episode> episodes = MakeEpisodes(20);
  WriteDataset(path, episodes);

  auto reader = DatasetReader::Open(path);
  ASSERT_TRUE(reader.ok()) << reader.status().ToString();
  DatasetHeader expected_header = MakeHeader();
  expected_header.format_version = kDatasetFormatVersion;
  EXPECT_EQ((*reader)->header(), expected_header);
  Episode episode;
  for (const Episode& expected : episodes) {
    StatusOr<bool> more = (*reader)->Next(&episode);
    ASSERT_TRUE(more.ok()) << more.status().ToString();
    ASSERT_TRUE(*more);
    ExpectSameEpisode(episode, expected);
  }
  StatusOr<bool> more = (*reader)->Next(&episode);
  ASSERT_TRUE(more.ok());
  EXPECT_FALSE(*more);
  EXPECT_EQ((*reader)->episodes_read(), 20);
}

TEST(DatasetWriterTest, FileStartsWithMagicThenFramedHeaderRecord) {
  io::TempDirectory dir = MakeTempDir();
  const std::string path = dir.File("d.spirlds");
  WriteDataset(path, {});
  const std::string bytes = ReadBytes(path);
  ASSERT_GE(bytes.size(), 16u);
  EXPECT_EQ(bytes.substr(0, 8), "SPIRLDS1");
  const uint32_t length = io::LoadUint32LE(bytes.data() + 8);
  EXPECT_EQ(bytes.size(), 16u + length);
  proto::DatasetHeader header;
  ASSERT_TRUE(header.ParseFromString(bytes.substr(16)));
  EXPECT_EQ(header.format_version(), kDatasetFormatVersion);
  EXPECT_EQ(header.domain(), "maze");
  EXPECT_EQ(header.obs_dim(), static_cast<uint32_t>(kObsDim));
}

TEST(DatasetWriterTest, EmptyDatasetHasHeaderAndNoEpisodes) {
  io::TempDirectory dir = MakeTempDir();
  const std::string path = dir.File("empty.spirlds");
  WriteDataset(path, {});
  auto reader = DatasetReader::Open(path);
  ASSERT_TRUE(reader.ok()) << reader.status().ToString();
  EXPECT_EQ((*reader)->header().domain, "maze");
  Episode episode;
  StatusOr<bool> more = (*reader)->Next(&episode);
  ASSERT_TRUE(more.ok());
  EXPECT_FALSE(*more);
}

TEST(DatasetWriterTest, WritesToPartialFileAndRenamesOnlyOnClose) {
  io::TempDirectory dir = MakeTempDir();
  const std::string path = dir.File("d.spirlds");
  auto writer = DatasetWriter::Create(path, MakeHeader());
  ASSERT_TRUE(writer.ok());
  ASSERT_TRUE((*writer)->Append(MakeEpisode(0, 5)).ok());
  EXPECT_FALSE(std::filesystem::exists(path));
  EXPECT_TRUE(std::filesystem::exists(path + ".partial"));
  ASSERT_TRUE((*writer)->Close().ok());
  EXPECT_TRUE(std::filesystem::exists(path));
  EXPECT_FALSE(std::filesystem::exists(path + ".partial"));
  EXPECT_EQ((*writer)->episodes_written(), 1);
  EXPECT_EQ((*writer)->steps_written(), 5);
  EXPECT_EQ((*writer)->Close().code(), StatusCode::kFailedPrecondition);
  EXPECT_EQ((*writer)->Append(MakeEpisode(1, 5)).code(), StatusCode::kFailedPrecondition);
}

TEST(DatasetWriterTest, AbandonedWriterLeavesOnlyPartialFileAndReaderSaysSo) {
  io::TempDirectory dir = MakeTempDir();
  const std::string path = dir.File("d.spirlds");
  {
    auto writer = DatasetWriter::Create(path, MakeHeader());
    ASSERT_TRUE(writer.ok());
    ASSERT_TRUE((*writer)->Append(MakeEpisode(0, 5)).ok());
  }  // destroyed without Close(), as in a crash
  EXPECT_FALSE(std::filesystem::exists(path));
  EXPECT_TRUE(std::filesystem::exists(path + ".partial"));
  auto reader = DatasetReader::Open(path);
  ASSERT_FALSE(reader.ok());
  EXPECT_EQ(reader.status().code(), StatusCode::kNotFound);
  EXPECT_THAT(reader.status().message(), HasSubstr(".partial exists"));
}

TEST(DatasetWriterTest, ReplacesAnExistingDatasetOnlyOnClose) {
  io::TempDirectory dir = MakeTempDir();
  const std::string path = dir.File("d.spirlds");
  WriteDataset(path, MakeEpisodes(3));
  auto writer = DatasetWriter::Create(path, MakeHeader());
  ASSERT_TRUE(writer.ok());
  ASSERT_TRUE((*writer)->Append(MakeEpisode(9, 2)).ok());
  std::vector<Episode> read;
  ASSERT_TRUE(ReadAll(path, &read).ok());
  EXPECT_EQ(read.size(), 3u);  // the old file is intact while the new one is written
  ASSERT_TRUE((*writer)->Close().ok());
  read.clear();
  ASSERT_TRUE(ReadAll(path, &read).ok());
  ASSERT_EQ(read.size(), 1u);
  EXPECT_EQ(read[0].seed, 1009u);
}

TEST(DatasetWriterTest, RejectsDimensionMismatchesWithEpisodeIndexAndStaysUsable) {
  io::TempDirectory dir = MakeTempDir();
  const std::string path = dir.File("d.spirlds");
  auto writer = DatasetWriter::Create(path, MakeHeader());
  ASSERT_TRUE(writer.ok());
  ASSERT_TRUE((*writer)->Append(MakeEpisode(0, 4)).ok());
  ASSERT_TRUE((*writer)->Append(MakeEpisode(1, 4)).ok());

  Episode short_obs = MakeEpisode(2, 4);
  short_obs.observations.pop_back();
  Status s = (*writer)->Append(short_obs);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_THAT(s.message(), HasSubstr("episode 2"));
  EXPECT_THAT(s.message(), HasSubstr("observations has 11 values, expected length 4 x obs_dim 3"));

  Episode long_actions = MakeEpisode(2, 4);
  long_actions.actions.push_back(0.0f);
  s = (*writer)->Append(long_actions);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_THAT(s.message(), HasSubstr("actions has 9 values"));

  Episode empty;
  s = (*writer)->Append(empty);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_THAT(s.message(), HasSubstr("no steps"));

  ASSERT_TRUE((*writer)->Append(MakeEpisode(2, 4)).ok());
  ASSERT_TRUE((*writer)->Close().ok());
  std::vector<Episode> read;
  ASSERT_TRUE(ReadAll(path, &read).ok());
  ASSERT_EQ(read.size(), 3u);
  ExpectSameEpisode(read[2], MakeEpisode(2, 4));
}

TEST(DatasetWriterTest, RejectsNanAndInfNamingEpisodeStepAndDimension) {
  io::TempDirectory dir = MakeTempDir();
  auto writer = DatasetWriter::Create(dir.File("d.spirlds"), MakeHeader());
  ASSERT_TRUE(writer.ok());
  ASSERT_TRUE((*writer)->Append(MakeEpisode(0, 4)).ok());

  Episode nan_obs = MakeEpisode(1, 4);
  nan_obs.observations[2 * kObsDim + 1] = std::numeric_limits<float>::quiet_NaN();
  Status s = (*writer)->Append(nan_obs);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_THAT(s.message(), HasSubstr("episode 1"));
  EXPECT_THAT(s.message(), HasSubstr("observations[7] (step 2, dim 1) is NaN"));

  Episode inf_action = MakeEpisode(1, 4);
  inf_action.actions[3] = -std::numeric_limits<float>::infinity();
  s = (*writer)->Append(inf_action);
  EXPECT_THAT(s.message(), HasSubstr("actions[3] (step 1, dim 1) is -Inf"));

  Episode inf_reward = MakeEpisode(1, 4);
  inf_reward.rewards[0] = std::numeric_limits<float>::infinity();
  s = (*writer)->Append(inf_reward);
  EXPECT_THAT(s.message(), HasSubstr("rewards[0] (step 0, dim 0) is +Inf"));
  EXPECT_EQ((*writer)->episodes_written(), 1);
  EXPECT_TRUE((*writer)->Close().ok());
}

TEST(DatasetWriterTest, RejectsInvalidHeaders) {
  io::TempDirectory dir = MakeTempDir();
  const std::string path = dir.File("d.spirlds");
  DatasetHeader header = MakeHeader();
  header.obs_dim = 0;
  EXPECT_THAT(DatasetWriter::Create(path, header).status().message(), HasSubstr("obs_dim"));
  header = MakeHeader();
  header.action_dim = -1;
  EXPECT_THAT(DatasetWriter::Create(path, header).status().message(), HasSubstr("action_dim"));
  header = MakeHeader();
  header.domain = "";
  EXPECT_THAT(DatasetWriter::Create(path, header).status().message(), HasSubstr("domain"));
  header = MakeHeader();
  header.obs_parts = {{"a", 0, 2}, {"b", 1, 2}};
  EXPECT_THAT(DatasetWriter::Create(path, header).status().message(), HasSubstr("overlap"));
  header.obs_parts = {{"a", 0, 2}, {"a", 2, 1}};
  EXPECT_THAT(DatasetWriter::Create(path, header).status().message(), HasSubstr("duplicate"));
  header.obs_parts = {{"a", 2, 2}};
  EXPECT_THAT(DatasetWriter::Create(path, header).status().message(), HasSubstr("outside"));
  EXPECT_FALSE(std::filesystem::exists(path + ".partial"));
}

TEST(DatasetWriterTest, CreateInMissingDirectoryNamesThePath) {
  io::TempDirectory dir = MakeTempDir();
  const std::string path = dir.File("missing/d.spirlds");
  auto writer = DatasetWriter::Create(path, MakeHeader());
  ASSERT_FALSE(writer.ok());
  EXPECT_EQ(writer.status().code(), StatusCode::kNotFound);
  EXPECT_THAT(writer.status().message(), HasSubstr(path));
}

TEST(DatasetReaderTest, ReportsTruncationWithByteOffsetAndKeepsEarlierEpisodes) {
  io::TempDirectory dir = MakeTempDir();
  const std::string full_path = dir.File("full.spirlds");
  const std::vector<Episode> episodes = MakeEpisodes(6);
  const std::vector<uint64_t> offsets = WriteDataset(full_path, episodes);
  const std::string bytes = ReadBytes(full_path);
  ASSERT_EQ(offsets.back(), bytes.size());
  const uint64_t first_episode = offsets[1];

  const std::string cut_path = dir.File("cut.spirlds");
  for (uint64_t cut = 0; cut < bytes.size(); ++cut) {
    SCOPED_TRACE("cut at " + std::to_string(cut));
    WriteBytes(cut_path, std::string_view(bytes).substr(0, cut));
    std::vector<Episode> read;
    Status status = ReadAll(cut_path, &read);
    if (cut < first_episode) {  // magic or header record cut: the file cannot be opened
      EXPECT_EQ(status.code(), StatusCode::kDataLoss) << status.ToString();
      EXPECT_TRUE(read.empty());
      continue;
    }
    // Episodes whose records end at or before the cut are readable, in order.
    size_t complete = 0;
    while (complete < episodes.size() && offsets[complete + 2] <= cut) ++complete;
    ASSERT_EQ(read.size(), complete);
    for (size_t i = 0; i < complete; ++i) ExpectSameEpisode(read[i], episodes[i]);
    if (offsets[complete + 1] == cut) {
      // A cut exactly at a record boundary looks like a shorter, complete dataset; the
      // writer's ".partial" protocol is what guards against that.
      EXPECT_TRUE(status.ok()) << status.ToString();
    } else {
      EXPECT_EQ(status.code(), StatusCode::kDataLoss);
      EXPECT_THAT(status.message(),
                  HasSubstr("truncated record at byte " + std::to_string(offsets[complete + 1])));
      EXPECT_THAT(status.message(), HasSubstr(cut_path));
    }
  }
}

TEST(DatasetReaderTest, FlippedPayloadByteIsChecksumMismatchNamingTheRecordOffset) {
  io::TempDirectory dir = MakeTempDir();
  const std::string path = dir.File("d.spirlds");
  const std::vector<Episode> episodes = MakeEpisodes(5);
  const std::vector<uint64_t> offsets = WriteDataset(path, episodes);
  std::string bytes = ReadBytes(path);
  const uint64_t third = offsets[1 + 3];  // record of episode 3
  bytes[third + io::kRecordHeaderBytes + 5] ^= 0x01;
  WriteBytes(path, bytes);

  std::vector<Episode> read;
  Status status = ReadAll(path, &read);
  EXPECT_EQ(status.code(), StatusCode::kDataLoss);
  EXPECT_THAT(status.message(), HasSubstr("checksum mismatch at byte " + std::to_string(third)));
  ASSERT_EQ(read.size(), 3u);
  for (size_t i = 0; i < 3; ++i) ExpectSameEpisode(read[i], episodes[i]);
}

TEST(DatasetReaderTest, DetectsAnySingleByteCorruptionAndKeepsEarlierEpisodes) {
  io::TempDirectory dir = MakeTempDir();
  const std::string path = dir.File("d.spirlds");
  const std::vector<Episode> episodes = MakeEpisodes(3);
  const std::vector<uint64_t> offsets = WriteDataset(path, episodes);
  const std::string bytes = ReadBytes(path);
  const std::string bad_path = dir.File("bad.spirlds");
  for (size_t pos = 0; pos < bytes.size(); ++pos) {
    SCOPED_TRACE("byte " + std::to_string(pos));
    std::string corrupt = bytes;
    corrupt[pos] ^= 0x5A;
    WriteBytes(bad_path, corrupt);
    std::vector<Episode> read;
    Status status = ReadAll(bad_path, &read);
    EXPECT_EQ(status.code(), StatusCode::kDataLoss) << status.ToString();
    size_t intact = 0;  // episodes whose records end before the corrupt byte
    while (intact < episodes.size() && offsets[intact + 2] <= pos) ++intact;
    ASSERT_EQ(read.size(), intact);
    for (size_t i = 0; i < intact; ++i) ExpectSameEpisode(read[i], episodes[i]);
  }
}

TEST(DatasetReaderTest, RandomGarbageAfterAValidPrefixIsDataLossNeverACrash) {
  io::TempDirectory dir = MakeTempDir();
  const std::string path = dir.File("d.spirlds");
  WriteDataset(path, MakeEpisodes(2));
  const std::string valid = ReadBytes(path);
  std::mt19937 rng(123);
  const std::string bad_path = dir.File("bad.spirlds");
  for (int trial = 0; trial < 300; ++trial) {
    std::string bytes = valid;
    const size_t garbage = 1 + rng() % 64;
    for (size_t i = 0; i < garbage; ++i) bytes.push_back(static_cast<char>(rng()));
    WriteBytes(bad_path, bytes);
    std::vector<Episode> read;
    Status status = ReadAll(bad_path, &read);
    EXPECT_EQ(status.code(), StatusCode::kDataLoss) << "trial " << trial;
    EXPECT_EQ(read.size(), 2u);
  }
}

TEST(DatasetReaderTest, RejectsWrongMagic) {
  io::TempDirectory dir = MakeTempDir();
  const std::string path = dir.File("d.spirlds");
  WriteDataset(path, MakeEpisodes(2));
  std::string bytes = ReadBytes(path);
  bytes.replace(0, 8, "SPIRLDS2");
  WriteBytes(path, bytes);
  auto reader = DatasetReader::Open(path);
  ASSERT_FALSE(reader.ok());
  EXPECT_EQ(reader.status().code(), StatusCode::kDataLoss);
  EXPECT_THAT(reader.status().message(), HasSubstr("bad magic at byte 0"));

  WriteBytes(path, "hello");  // shorter than the magic
  EXPECT_EQ(DatasetReader::Open(path).status().code(), StatusCode::kDataLoss);
}

TEST(DatasetReaderTest, RejectsOversizedLengthFieldWithoutAllocatingIt) {
  io::TempDirectory dir = MakeTempDir();
  const std::string path = dir.File("d.spirlds");
  const std::vector<uint64_t> offsets = WriteDataset(path, MakeEpisodes(2));
  std::string bytes = ReadBytes(path);
  const uint64_t garbage_at = bytes.size();
  io::AppendUint32LE(&bytes, 0xFFFFFFF0u);  // a garbage length field
  io::AppendUint32LE(&bytes, 0);
  bytes.append(64, 'x');
  WriteBytes(path, bytes);
  std::vector<Episode> read;
  Status status = ReadAll(path, &read);
  EXPECT_EQ(status.code(), StatusCode::kDataLoss);
  EXPECT_THAT(status.message(), HasSubstr("record at byte " + std::to_string(garbage_at) +
                                          " claims 4294967280 bytes"));
  EXPECT_EQ(read.size(), 2u);

  // A length under the cap but past the end of the file is a truncation.
  bytes.resize(garbage_at);
  io::AppendUint32LE(&bytes, 1u << 20);
  io::AppendUint32LE(&bytes, 0);
  WriteBytes(path, bytes);
  read.clear();
  status = ReadAll(path, &read);
  EXPECT_THAT(status.message(),
              HasSubstr("truncated record at byte " + std::to_string(garbage_at)));
  EXPECT_EQ(read.size(), 2u);
}

TEST(DatasetReaderTest, ErrorIsStickyAndRewindReadsAgainFromTheFirstEpisode) {
  io::TempDirectory dir = MakeTempDir();
  const std::string path = dir.File("d.spirlds");
  const std::vector<Episode> episodes = MakeEpisodes(4);
  const std::vector<uint64_t> offsets = WriteDataset(path, episodes);
  std::string bytes = ReadBytes(path);
  bytes.resize(offsets[1 + 3] + 3);  // cut inside episode 3's record
  WriteBytes(path, bytes);

  auto reader = DatasetReader::Open(path);
  ASSERT_TRUE(reader.ok());
  Episode episode;
  for (int epoch = 0; epoch < 3; ++epoch) {
    for (int i = 0; i < 3; ++i) {
      StatusOr<bool> more = (*reader)->Next(&episode);
      ASSERT_TRUE(more.ok() && *more) << more.status().ToString();
      ExpectSameEpisode(episode, episodes[i]);
    }
    EXPECT_EQ((*reader)->Next(&episode).status().code(), StatusCode::kDataLoss);
    EXPECT_EQ((*reader)->Next(&episode).status().code(), StatusCode::kDataLoss);
    ASSERT_TRUE((*reader)->Rewind().ok());
    EXPECT_EQ((*reader)->episodes_read(), 0);
  }
}

TEST(DatasetReaderTest, RewindGivesIdenticalEpochs) {
  io::TempDirectory dir = MakeTempDir();
  const std::string path = dir.File("d.spirlds");
  const std::vector<Episode> episodes = MakeEpisodes(7);
  WriteDataset(path, episodes);
  auto reader = DatasetReader::Open(path);
  ASSERT_TRUE(reader.ok());
  Episode episode;
  for (int epoch = 0; epoch < 3; ++epoch) {
    ASSERT_TRUE((*reader)->Rewind().ok());
    size_t n = 0;
    while (*(*reader)->Next(&episode)) ExpectSameEpisode(episode, episodes[n++]);
    EXPECT_EQ(n, episodes.size());
  }
}

TEST(DatasetReaderTest, StreamsEpisodesLargerThanTheReadBuffer) {
  io::TempDirectory dir = MakeTempDir();
  const std::string path = dir.File("d.spirlds");
  // ~2.4 MB and ~0.5 MB records, so records both bypass and straddle the 1 MiB buffer.
  const std::vector<Episode> episodes = {MakeEpisode(0, 120000), MakeEpisode(1, 25000),
                                         MakeEpisode(2, 3), MakeEpisode(3, 70000),
                                         MakeEpisode(4, 25000)};
  WriteDataset(path, episodes);
  std::vector<Episode> read;
  ASSERT_TRUE(ReadAll(path, &read).ok());
  ASSERT_EQ(read.size(), episodes.size());
  for (size_t i = 0; i < read.size(); ++i) ExpectSameEpisode(read[i], episodes[i]);
}

TEST(DatasetReaderTest, MissingFileIsNotFound) {
  io::TempDirectory dir = MakeTempDir();
  auto reader = DatasetReader::Open(dir.File("nope.spirlds"));
  ASSERT_FALSE(reader.ok());
  EXPECT_EQ(reader.status().code(), StatusCode::kNotFound);
  EXPECT_THAT(reader.status().message(), HasSubstr("nope.spirlds"));
}

// Writes a file record by record, bypassing the DatasetWriter's checks.
void WriteRawDataset(const std::string& path, const proto::DatasetHeader& header,
                     const std::vector<proto::EpisodeRecord>& records) {
  auto writer = io::RecordFileWriter::Create(path, kDatasetMagic);
  ASSERT_TRUE(writer.ok());
  ASSERT_TRUE((*writer)->Append(header.SerializeAsString()).ok());
  for (const auto& record : records)
    ASSERT_TRUE((*writer)->Append(record.SerializeAsString()).ok());
  ASSERT_TRUE((*writer)->Close().ok());
}

TEST(DatasetReaderTest, RejectsUnsupportedFormatVersion) {
  io::TempDirectory dir = MakeTempDir();
  const std::string path = dir.File("d.spirlds");
  proto::DatasetHeader header;
  HeaderToProto(MakeHeader(), &header);
  header.set_format_version(kDatasetFormatVersion + 1);
  WriteRawDataset(path, header, {});
  auto reader = DatasetReader::Open(path);
  ASSERT_FALSE(reader.ok());
  EXPECT_EQ(reader.status().code(), StatusCode::kInvalidArgument);
  EXPECT_THAT(reader.status().message(), HasSubstr("unsupported dataset format version 2"));
}

TEST(DatasetReaderTest, RejectsRecordsThatDisagreeWithTheHeaderAsDataLoss) {
  io::TempDirectory dir = MakeTempDir();
  const std::string path = dir.File("d.spirlds");
  proto::DatasetHeader header;
  HeaderToProto(MakeHeader(), &header);
  proto::EpisodeRecord good, short_obs, wrong_length;
  EpisodeToProto(MakeEpisode(0, 3), &good);
  EpisodeToProto(MakeEpisode(1, 3), &short_obs);
  short_obs.mutable_observations()->RemoveLast();
  EpisodeToProto(MakeEpisode(2, 3), &wrong_length);
  wrong_length.set_length(4);

  WriteRawDataset(path, header, {good, short_obs});
  std::vector<Episode> read;
  Status status = ReadAll(path, &read);
  EXPECT_EQ(status.code(), StatusCode::kDataLoss);
  EXPECT_THAT(status.message(), HasSubstr("episode 1 record at byte"));
  EXPECT_THAT(status.message(), HasSubstr("observations has 8 values"));
  EXPECT_EQ(read.size(), 1u);

  WriteRawDataset(path, header, {good, wrong_length});
  read.clear();
  status = ReadAll(path, &read);
  EXPECT_THAT(status.message(), HasSubstr("length field says 4 but it holds 3 rewards"));
  EXPECT_EQ(read.size(), 1u);
}

TEST(LoadDatasetTest, LoadsEveryEpisodeOrFailsWithTheFirstError) {
  io::TempDirectory dir = MakeTempDir();
  const std::string path = dir.File("d.spirlds");
  const std::vector<Episode> episodes = MakeEpisodes(5);
  const std::vector<uint64_t> offsets = WriteDataset(path, episodes);
  StatusOr<LoadedDataset> loaded = LoadDataset(path);
  ASSERT_TRUE(loaded.ok()) << loaded.status().ToString();
  EXPECT_EQ(loaded->header.domain, "maze");
  ASSERT_EQ(loaded->episodes.size(), episodes.size());
  int64_t steps = 0;
  for (size_t i = 0; i < episodes.size(); ++i) {
    ExpectSameEpisode(loaded->episodes[i], episodes[i]);
    steps += episodes[i].length();
  }
  EXPECT_EQ(loaded->steps, steps);

  std::string bytes = ReadBytes(path);
  bytes.resize(offsets[1 + 4] + 10);
  WriteBytes(path, bytes);
  loaded = LoadDataset(path);
  ASSERT_FALSE(loaded.ok());
  EXPECT_THAT(loaded.status().message(),
              HasSubstr("truncated record at byte " + std::to_string(offsets[1 + 4])));
}

TEST(EpisodeTest, ViewsStepsOfObservationsAndActions) {
  const Episode episode = MakeEpisode(1, 4);
  EXPECT_EQ(episode.length(), 4);
  auto obs = episode.observation(2, kObsDim);
  ASSERT_EQ(obs.size(), static_cast<size_t>(kObsDim));
  EXPECT_EQ(obs[1], episode.observations[2 * kObsDim + 1]);
  auto action = episode.action(3, kActionDim);
  EXPECT_EQ(action[0], episode.actions[3 * kActionDim]);
}

TEST(DatasetHeaderTest, NamesThePartOfEachObservationDimension) {
  const DatasetHeader header = MakeHeader();
  EXPECT_EQ(header.PartNameOf(0), "position");
  EXPECT_EQ(header.PartNameOf(1), "position");
  EXPECT_EQ(header.PartNameOf(2), "layout");
  EXPECT_EQ(header.PartNameOf(3), "");
}

}  // namespace
}  // namespace spirl::dataset
