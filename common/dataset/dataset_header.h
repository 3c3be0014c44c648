#pragma once
// DatasetHeader: what every episode of a dataset file has in common (domain, observation and
// action sizes, named observation parts, how the file was made), as a plain struct.

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "common/obs/obs_spec.h"
#include "common/status.h"

namespace spirl::dataset {

// The format version this build writes and reads.
inline constexpr uint32_t kDatasetFormatVersion = 1;
// The 8 bytes that open every dataset file.
inline constexpr std::string_view kDatasetMagic = "SPIRLDS1";

// A named slice [offset, offset + size) of the observation vector (common/obs/obs_spec.h).
using ObsPart = ::spirl::ObsPart;

// The first record of a dataset file.
struct DatasetHeader {
  uint32_t format_version = kDatasetFormatVersion;  // set by the writer; checked by the reader
  std::string domain;                               // e.g. "maze"
  int obs_dim = 0;
  int action_dim = 0;
  std::vector<ObsPart> obs_parts;  // optional; disjoint, inside [0, obs_dim)
  std::string generator;           // free text: command line and seed that made the file

  // Returns the name of the part holding observation dimension `dim`, or "" if none does.
  std::string PartNameOf(int dim) const;

  bool operator==(const DatasetHeader&) const = default;
};

// Checks a header before it is written: non-empty domain, obs_dim and action_dim >= 1, and
// obs_parts with unique non-empty names, size >= 1, inside the observation and disjoint.
// Returns InvalidArgument naming the field.
Status ValidateDatasetHeader(const DatasetHeader& header);

}  // namespace spirl::dataset
