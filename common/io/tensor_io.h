#pragma once
// Named parameter tensors <-> proto::TensorSet (the one format of checkpoints and parameter
// snapshots), and TensorSet files with a checksummed header. Independent of any nn types:
// callers pass column-major float matrices by name (a vector is an n x 1 matrix).

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "common/status.h"
#include "proto/tensor.pb.h"

namespace spirl::io {

// Value of TensorSet.format_version that PackTensors writes and UnpackTensors accepts.
inline constexpr uint32_t kTensorSetFormatVersion = 1;

// File framing: magic, then uint32 file format version, uint32 CRC32C of the payload,
// uint64 payload length (little-endian), then the serialised TensorSet.
inline constexpr std::string_view kTensorFileMagic = "SPIRLTS1";
inline constexpr uint32_t kTensorFileFormatVersion = 1;
inline constexpr size_t kTensorFileHeaderBytes = 24;

// One tensor by name; `value` is read by PackTensors and overwritten by UnpackTensors.
struct NamedTensor {
  std::string name;
  Eigen::MatrixXf* value = nullptr;
};

// Replaces set->tensors with one Tensor per entry, in order: shape [rows, cols], data
// column-major; sets format_version (model and version are the caller's). InvalidArgument
// for an empty or duplicate name, a null value, or a NaN/Inf value (naming the tensor).
Status PackTensors(const std::vector<NamedTensor>& tensors, proto::TensorSet* set);

// The tensors of `set` whose names `expected` lists, in the set's order, with its format
// version: what to UnpackTensors from a file that also holds others (a checkpoint's trainer
// state, an agent file's critics when only the policy is wanted).
proto::TensorSet TensorsNamedIn(const proto::TensorSet& set,
                                const std::vector<NamedTensor>& expected);

// The index of the tensor called `name` in `set`, or -1.
int TensorIndex(const proto::TensorSet& set, std::string_view name);
// Whether `set` holds a tensor of that name: for the optional tensors a reader expects only
// where a newer writer stored them.
bool HasTensor(const proto::TensorSet& set, std::string_view name);

// Copies the tensors of `set` into the expected matrices, all or nothing: nothing is written
// unless every check passes. InvalidArgument (naming the tensor) when the format version is
// not kTensorSetFormatVersion, an expected name is missing or present more than once, a
// tensor not in `expected` is present, a shape differs from the matrix's current shape
// ([rows, cols], or [n] for an n x 1 matrix), data size != product(shape), or a value is
// NaN/Inf.
Status UnpackTensors(const proto::TensorSet& set, const std::vector<NamedTensor>& expected);

// The file bytes for `set` (header + payload), and back. DecodeTensorFile returns DataLoss
// for a bad magic, short file, length or checksum mismatch, or a payload that does not
// parse, naming `source` (e.g. the path); InvalidArgument for an unknown file version.
std::string EncodeTensorFile(const proto::TensorSet& set);
StatusOr<proto::TensorSet> DecodeTensorFile(std::string_view bytes, std::string_view source);

// EncodeTensorFile written atomically (WriteFileAtomically), and ReadFile + DecodeTensorFile.
Status SaveTensorSet(const std::string& path, const proto::TensorSet& set);
StatusOr<proto::TensorSet> LoadTensorSet(const std::string& path);

}  // namespace spirl::io
