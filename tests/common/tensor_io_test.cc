#include "common/io/tensor_io.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <string>

#include "common/io/atomic_file.h"
#include "common/io/temp_dir.h"

namespace spirl::io {
namespace {

using ::testing::HasSubstr;

struct Model {
  Eigen::MatrixXf weight = Eigen::MatrixXf::Zero(3, 2);
  Eigen::MatrixXf bias = Eigen::MatrixXf::Zero(3, 1);
  std::vector<NamedTensor> Tensors() { return {{"layer/weight", &weight}, {"layer/bias", &bias}}; }
};

Model MakeFilledModel() {
  Model m;
  m.weight << 1, 2, 3, 4, 5, 6;
  m.bias << -1, 0.5f, 7;
  return m;
}

proto::TensorSet PackOrDie(Model* model) {
  proto::TensorSet set;
  Status s = PackTensors(model->Tensors(), &set);
  EXPECT_TRUE(s.ok()) << s.ToString();
  return set;
}

TEST(TensorIoTest, PacksShapesAndColumnMajorData) {
  Model model = MakeFilledModel();
  proto::TensorSet set = PackOrDie(&model);
  EXPECT_EQ(set.format_version(), kTensorSetFormatVersion);
  ASSERT_EQ(set.tensors_size(), 2);
  const proto::Tensor& w = set.tensors(0);
  EXPECT_EQ(w.name(), "layer/weight");
  ASSERT_EQ(w.shape_size(), 2);
  EXPECT_EQ(w.shape(0), 3);
  EXPECT_EQ(w.shape(1), 2);
  ASSERT_EQ(w.data_size(), 6);
  // Column-major: first column (1, 3, 5), then (2, 4, 6).
  EXPECT_EQ(w.data(0), 1);
  EXPECT_EQ(w.data(1), 3);
  EXPECT_EQ(w.data(2), 5);
  EXPECT_EQ(w.data(3), 2);
  EXPECT_EQ(set.tensors(1).shape(1), 1);
}

TEST(TensorIoTest, UnpackRoundTripsValues) {
  Model source = MakeFilledModel();
  proto::TensorSet set = PackOrDie(&source);
  Model target;
  ASSERT_TRUE(UnpackTensors(set, target.Tensors()).ok());
  EXPECT_EQ(target.weight, source.weight);
  EXPECT_EQ(target.bias, source.bias);
}

TEST(TensorIoTest, UnpackMatchesByNameNotOrderAndAcceptsVectorShape) {
  Model source = MakeFilledModel();
  proto::TensorSet set = PackOrDie(&source);
  set.mutable_tensors()->SwapElements(0, 1);
  proto::Tensor* bias = set.mutable_tensors(0);
  bias->clear_shape();
  bias->add_shape(3);  // [n] for an n x 1 matrix
  Model target;
  ASSERT_TRUE(UnpackTensors(set, target.Tensors()).ok());
  EXPECT_EQ(target.bias, source.bias);
}

// Expects UnpackTensors to fail mentioning `substring` and to leave the target untouched.
void ExpectUnpackFails(const proto::TensorSet& set, const std::string& substring) {
  Model target;
  Status s = UnpackTensors(set, target.Tensors());
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_THAT(s.message(), HasSubstr(substring));
  EXPECT_TRUE(target.weight.isZero());
  EXPECT_TRUE(target.bias.isZero());
}

TEST(TensorIoTest, UnpackRejectsMissingTensorNamingIt) {
  Model source = MakeFilledModel();
  proto::TensorSet set = PackOrDie(&source);
  set.mutable_tensors()->RemoveLast();
  ExpectUnpackFails(set, "tensor \"layer/bias\": missing");
}

TEST(TensorIoTest, HasTensorFindsANameOnlyWhereTheSetHoldsIt) {
  Eigen::MatrixXf a = Eigen::MatrixXf::Ones(1, 1), b = Eigen::MatrixXf::Zero(2, 1);
  proto::TensorSet set;
  ASSERT_TRUE(PackTensors({{"a", &a}, {"alpha/peak", &b}}, &set).ok());
  EXPECT_TRUE(HasTensor(set, "a"));
  EXPECT_TRUE(HasTensor(set, "alpha/peak"));
  EXPECT_FALSE(HasTensor(set, "alpha"));
  EXPECT_FALSE(HasTensor(proto::TensorSet(), "a"));
  EXPECT_EQ(TensorIndex(set, "a"), 0);
  EXPECT_EQ(TensorIndex(set, "alpha/peak"), 1);
  EXPECT_EQ(TensorIndex(set, "alpha"), -1);
}

TEST(TensorIoTest, UnpackRejectsDuplicateTensor) {
  Model source = MakeFilledModel();
  proto::TensorSet set = PackOrDie(&source);
  *set.add_tensors() = set.tensors(0);
  ExpectUnpackFails(set, "tensor \"layer/weight\": present more than once");
}

TEST(TensorIoTest, UnpackRejectsUnexpectedExtraTensor) {
  Model source = MakeFilledModel();
  proto::TensorSet set = PackOrDie(&source);
  proto::Tensor* extra = set.add_tensors();
  extra->set_name("layer/gamma");
  extra->add_shape(1);
  extra->add_data(1.0f);
  ExpectUnpackFails(set, "tensor \"layer/gamma\": unexpected");
}

TEST(TensorIoTest, UnpackRejectsShapeMismatch) {
  Model source = MakeFilledModel();
  proto::TensorSet set = PackOrDie(&source);
  set.mutable_tensors(0)->set_shape(0, 2);
  set.mutable_tensors(0)->set_shape(1, 3);
  ExpectUnpackFails(set,
                    "tensor \"layer/weight\": shape [2, 3] does not match the expected [3, 2]");
  set = PackOrDie(&source);
  set.mutable_tensors(0)->clear_shape();
  set.mutable_tensors(0)->add_shape(6);  // [n] only fits an n x 1 matrix
  ExpectUnpackFails(set, "shape [6]");
}

TEST(TensorIoTest, UnpackRejectsDataSizeThatDoesNotMatchShape) {
  Model source = MakeFilledModel();
  proto::TensorSet set = PackOrDie(&source);
  set.mutable_tensors(1)->add_data(0.0f);
  ExpectUnpackFails(set, "tensor \"layer/bias\": 4 values for shape [3, 1]");
}

TEST(TensorIoTest, UnpackRejectsNanAndInfNamingTheTensor) {
  Model source = MakeFilledModel();
  proto::TensorSet set = PackOrDie(&source);
  set.mutable_tensors(1)->set_data(2, std::numeric_limits<float>::quiet_NaN());
  ExpectUnpackFails(set, "tensor \"layer/bias\": value 2 is NaN");
  set = PackOrDie(&source);
  set.mutable_tensors(0)->set_data(0, std::numeric_limits<float>::infinity());
  ExpectUnpackFails(set, "tensor \"layer/weight\": value 0 is Inf");
}

TEST(TensorIoTest, UnpackRejectsUnknownFormatVersion) {
  Model source = MakeFilledModel();
  proto::TensorSet set = PackOrDie(&source);
  set.set_format_version(99);
  ExpectUnpackFails(set, "format_version 99");
}

TEST(TensorIoTest, PackRejectsDuplicateNamesNullsAndNonFiniteValues) {
  Eigen::MatrixXf a = Eigen::MatrixXf::Ones(2, 2);
  proto::TensorSet set;
  EXPECT_THAT(PackTensors({{"a", &a}, {"a", &a}}, &set).message(), HasSubstr("duplicate"));
  EXPECT_THAT(PackTensors({{"b", nullptr}}, &set).message(), HasSubstr("\"b\": null"));
  EXPECT_FALSE(PackTensors({{"", &a}}, &set).ok());
  a(1, 1) = -std::numeric_limits<float>::infinity();
  EXPECT_THAT(PackTensors({{"a", &a}}, &set).message(), HasSubstr("tensor \"a\": value 3 is Inf"));
}

TEST(TensorIoTest, PacksEmptyMatrices) {
  Eigen::MatrixXf empty(0, 4);
  proto::TensorSet set;
  ASSERT_TRUE(PackTensors({{"empty", &empty}}, &set).ok());
  Eigen::MatrixXf target(0, 4);
  EXPECT_TRUE(UnpackTensors(set, {{"empty", &target}}).ok());
}

TEST(TensorFileTest, SavesAndLoadsATensorSet) {
  auto dir = TempDirectory::Create("tensor_io_test_", ::testing::TempDir());
  ASSERT_TRUE(dir.ok());
  Model source = MakeFilledModel();
  proto::TensorSet set = PackOrDie(&source);
  set.set_model("skill_prior");
  set.set_version(12);
  const std::string path = dir->File("prior.ckpt");
  ASSERT_TRUE(SaveTensorSet(path, set).ok());
  StatusOr<proto::TensorSet> loaded = LoadTensorSet(path);
  ASSERT_TRUE(loaded.ok()) << loaded.status().ToString();
  EXPECT_EQ(loaded->SerializeAsString(), set.SerializeAsString());
  Model target;
  ASSERT_TRUE(UnpackTensors(*loaded, target.Tensors()).ok());
  EXPECT_EQ(target.weight, source.weight);

  std::string bytes = *ReadFile(path);
  EXPECT_EQ(bytes.substr(0, 8), "SPIRLTS1");
}

TEST(TensorFileTest, DetectsEveryCorruptedOrTruncatedFile) {
  Model source = MakeFilledModel();
  proto::TensorSet set = PackOrDie(&source);
  const std::string bytes = EncodeTensorFile(set);
  for (size_t pos = 0; pos < bytes.size(); ++pos) {
    std::string corrupt = bytes;
    corrupt[pos] ^= 0x20;
    EXPECT_FALSE(DecodeTensorFile(corrupt, "x.ckpt").ok()) << "flipped byte " << pos;
  }
  for (size_t cut = 0; cut < bytes.size(); ++cut) {
    StatusOr<proto::TensorSet> decoded = DecodeTensorFile(bytes.substr(0, cut), "x.ckpt");
    ASSERT_FALSE(decoded.ok()) << "cut at " << cut;
    EXPECT_EQ(decoded.status().code(), StatusCode::kDataLoss);
  }
  EXPECT_TRUE(DecodeTensorFile(bytes, "x.ckpt").ok());
}

TEST(TensorFileTest, NamesTheProblemAndTheFile) {
  Model source = MakeFilledModel();
  const std::string bytes = EncodeTensorFile(PackOrDie(&source));
  std::string flipped = bytes;
  flipped.back() ^= 0x01;
  EXPECT_THAT(DecodeTensorFile(flipped, "a.ckpt").status().message(),
              HasSubstr("a.ckpt: checksum mismatch"));
  EXPECT_THAT(DecodeTensorFile(bytes.substr(0, bytes.size() - 3), "a.ckpt").status().message(),
              HasSubstr("(truncated)"));
  std::string magic = bytes;
  magic[0] = 'X';
  EXPECT_THAT(DecodeTensorFile(magic, "a.ckpt").status().message(), HasSubstr("bad magic"));
  std::string version = bytes;
  version[8] = 7;
  StatusOr<proto::TensorSet> v = DecodeTensorFile(version, "a.ckpt");
  EXPECT_EQ(v.status().code(), StatusCode::kInvalidArgument);
  EXPECT_THAT(v.status().message(), HasSubstr("unsupported tensor file version 7"));
}

TEST(TensorFileTest, LoadReportsMissingFile) {
  auto dir = TempDirectory::Create("tensor_io_test_", ::testing::TempDir());
  ASSERT_TRUE(dir.ok());
  EXPECT_EQ(LoadTensorSet(dir->File("none.ckpt")).status().code(), StatusCode::kNotFound);
}

}  // namespace
}  // namespace spirl::io
