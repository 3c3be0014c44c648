#include "common/io/tensor_io.h"

#include <climits>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <unordered_map>
#include <unordered_set>

#include "common/io/atomic_file.h"
#include "common/io/crc32c.h"
#include "common/io/little_endian.h"

namespace spirl::io {
namespace {

std::string Quoted(std::string_view name) {
  std::string quoted;
  quoted.reserve(name.size() + 2);
  quoted.append("\"").append(name).append("\"");
  return quoted;
}

std::string ShapeString(const proto::Tensor& tensor) {
  std::string s = "[";
  for (int i = 0; i < tensor.shape_size(); ++i) {
    if (i > 0) s += ", ";
    s += std::to_string(tensor.shape(i));
  }
  return s + "]";
}

// Index of the first non-finite value, or -1.
int64_t FirstNonFinite(const float* data, int64_t n) {
  bool all_finite = true;
  for (int64_t i = 0; i < n; ++i) all_finite &= std::isfinite(data[i]);
  if (all_finite) return -1;
  for (int64_t i = 0; i < n; ++i) {
    if (!std::isfinite(data[i])) return i;
  }
  return -1;
}

Status NonFiniteError(std::string_view name, int64_t index, float value) {
  return InvalidArgumentError("tensor " + Quoted(name) + ": value " + std::to_string(index) +
                              " is " + (std::isnan(value) ? "NaN" : "Inf"));
}

bool ShapeMatches(const proto::Tensor& tensor, const Eigen::MatrixXf& m) {
  if (tensor.shape_size() == 2) return tensor.shape(0) == m.rows() && tensor.shape(1) == m.cols();
  if (tensor.shape_size() == 1) return m.cols() == 1 && tensor.shape(0) == m.rows();
  return false;
}

}  // namespace

Status PackTensors(const std::vector<NamedTensor>& tensors, proto::TensorSet* set) {
  std::unordered_set<std::string_view> names;
  for (const NamedTensor& t : tensors) {
    if (t.name.empty()) return InvalidArgumentError("PackTensors: empty tensor name");
    if (t.value == nullptr) return InvalidArgumentError("tensor " + Quoted(t.name) + ": null");
    if (!names.insert(t.name).second) {
      return InvalidArgumentError("tensor " + Quoted(t.name) + ": duplicate name");
    }
    const int64_t bad = FirstNonFinite(t.value->data(), t.value->size());
    if (bad >= 0) return NonFiniteError(t.name, bad, t.value->data()[bad]);
  }
  set->set_format_version(kTensorSetFormatVersion);
  set->clear_tensors();
  for (const NamedTensor& t : tensors) {
    proto::Tensor* out = set->add_tensors();
    out->set_name(t.name);
    out->add_shape(t.value->rows());
    out->add_shape(t.value->cols());
    out->mutable_data()->Resize(static_cast<int>(t.value->size()), 0.0f);
    if (t.value->size() > 0) {
      std::memcpy(out->mutable_data()->mutable_data(), t.value->data(),
                  sizeof(float) * static_cast<size_t>(t.value->size()));
    }
  }
  return OkStatus();
}

proto::TensorSet TensorsNamedIn(const proto::TensorSet& set,
                                const std::vector<NamedTensor>& expected) {
  proto::TensorSet subset;
  subset.set_format_version(set.format_version());
  for (const proto::Tensor& t : set.tensors()) {
    for (const NamedTensor& e : expected) {
      if (e.name == t.name()) {
        *subset.add_tensors() = t;
        break;
      }
    }
  }
  return subset;
}

int TensorIndex(const proto::TensorSet& set, std::string_view name) {
  for (int i = 0; i < set.tensors_size(); ++i) {
    if (set.tensors(i).name() == name) return i;
  }
  return -1;
}

bool HasTensor(const proto::TensorSet& set, std::string_view name) {
  return TensorIndex(set, name) >= 0;
}

Status UnpackTensors(const proto::TensorSet& set, const std::vector<NamedTensor>& expected) {
  if (set.format_version() != kTensorSetFormatVersion) {
    return InvalidArgumentError("tensor set: unsupported format_version " +
                                std::to_string(set.format_version()) + " (expected " +
                                std::to_string(kTensorSetFormatVersion) + ")");
  }
  std::unordered_map<std::string_view, const proto::Tensor*> by_name;
  for (const proto::Tensor& tensor : set.tensors()) {
    if (!by_name.emplace(tensor.name(), &tensor).second) {
      return InvalidArgumentError("tensor " + Quoted(tensor.name()) + ": present more than once");
    }
  }
  std::unordered_set<std::string_view> expected_names;
  std::vector<const proto::Tensor*> sources;
  sources.reserve(expected.size());
  for (const NamedTensor& t : expected) {
    if (t.value == nullptr) return InvalidArgumentError("tensor " + Quoted(t.name) + ": null");
    if (!expected_names.insert(t.name).second) {
      return InvalidArgumentError("tensor " + Quoted(t.name) + ": expected twice");
    }
    auto it = by_name.find(t.name);
    if (it == by_name.end()) return InvalidArgumentError("tensor " + Quoted(t.name) + ": missing");
    const proto::Tensor& tensor = *it->second;
    if (!ShapeMatches(tensor, *t.value)) {
      return InvalidArgumentError("tensor " + Quoted(t.name) + ": shape " + ShapeString(tensor) +
                                  " does not match the expected [" +
                                  std::to_string(t.value->rows()) + ", " +
                                  std::to_string(t.value->cols()) + "]");
    }
    if (tensor.data_size() != t.value->size()) {
      return InvalidArgumentError("tensor " + Quoted(t.name) + ": " +
                                  std::to_string(tensor.data_size()) + " values for shape " +
                                  ShapeString(tensor));
    }
    const int64_t bad = FirstNonFinite(tensor.data().data(), tensor.data_size());
    if (bad >= 0) return NonFiniteError(t.name, bad, tensor.data(static_cast<int>(bad)));
    sources.push_back(&tensor);
  }
  for (const proto::Tensor& tensor : set.tensors()) {
    if (!expected_names.contains(tensor.name())) {
      return InvalidArgumentError("tensor " + Quoted(tensor.name()) +
                                  ": unexpected (not a tensor of this model)");
    }
  }
  for (size_t i = 0; i < expected.size(); ++i) {
    Eigen::MatrixXf& m = *expected[i].value;
    if (m.size() > 0) {
      std::memcpy(m.data(), sources[i]->data().data(),
                  sizeof(float) * static_cast<size_t>(m.size()));
    }
  }
  return OkStatus();
}

std::string EncodeTensorFile(const proto::TensorSet& set) {
  const std::string payload = set.SerializeAsString();
  std::string bytes;
  bytes.reserve(kTensorFileHeaderBytes + payload.size());
  bytes.append(kTensorFileMagic);
  AppendUint32LE(&bytes, kTensorFileFormatVersion);
  AppendUint32LE(&bytes, Crc32c(payload));
  AppendUint64LE(&bytes, payload.size());
  bytes.append(payload);
  return bytes;
}

StatusOr<proto::TensorSet> DecodeTensorFile(std::string_view bytes, std::string_view source) {
  const std::string where(source);
  if (bytes.size() < kTensorFileHeaderBytes) {
    return DataLossError(where + ": tensor file is " + std::to_string(bytes.size()) +
                         " bytes, shorter than its " + std::to_string(kTensorFileHeaderBytes) +
                         "-byte header");
  }
  if (bytes.substr(0, kTensorFileMagic.size()) != kTensorFileMagic) {
    return DataLossError(where + ": bad magic (expected \"" + std::string(kTensorFileMagic) +
                         "\"): not a tensor file");
  }
  const uint32_t version = LoadUint32LE(bytes.data() + 8);
  if (version != kTensorFileFormatVersion) {
    return InvalidArgumentError(where + ": unsupported tensor file version " +
                                std::to_string(version) + " (this build reads " +
                                std::to_string(kTensorFileFormatVersion) + ")");
  }
  const uint32_t expected_crc = LoadUint32LE(bytes.data() + 12);
  const uint64_t length = LoadUint64LE(bytes.data() + 16);
  const std::string_view payload = bytes.substr(kTensorFileHeaderBytes);
  if (length != payload.size()) {
    return DataLossError(where + ": header says " + std::to_string(length) +
                         " payload bytes but the file has " + std::to_string(payload.size()) +
                         (length > payload.size() ? " (truncated)" : ""));
  }
  if (Crc32c(payload) != expected_crc) {
    return DataLossError(where + ": checksum mismatch (corrupt tensor file)");
  }
  proto::TensorSet set;
  if (payload.size() > static_cast<size_t>(INT32_MAX) ||
      !set.ParseFromArray(payload.data(), static_cast<int>(payload.size()))) {
    return DataLossError(where + ": tensor set payload does not parse");
  }
  return set;
}

Status SaveTensorSet(const std::string& path, const proto::TensorSet& set) {
  return WriteFileAtomically(path, EncodeTensorFile(set));
}

StatusOr<proto::TensorSet> LoadTensorSet(const std::string& path) {
  SPIRL_ASSIGN_OR_RETURN(std::string bytes, ReadFile(path));
  return DecodeTensorFile(bytes, path);
}

}  // namespace spirl::io
