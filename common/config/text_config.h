#pragma once
// Typed configs in protobuf text format (.pbtxt): strict parsing (unknown fields are errors)
// with errors that read "file.pbtxt:LINE:COL: message", and printing back to text.

#include <google/protobuf/message.h>

#include <string>
#include <string_view>
#include <type_traits>

#include "common/io/atomic_file.h"
#include "common/status.h"

namespace spirl::config {

// Parses `text` into `*message` (cleared first). `source_name` (a path, or e.g. "<flag>")
// prefixes every error: InvalidArgument "run.pbtxt:3:5: Message type "spirl.proto.RunConfig"
// has no field named "sed"."; several errors are joined with "; ".
Status ParseTextInto(std::string_view text, std::string_view source_name,
                     google::protobuf::Message* message);

template <class Msg>
StatusOr<Msg> ParseTextConfig(std::string_view text, std::string_view source_name) {
  static_assert(std::is_base_of_v<google::protobuf::Message, Msg>);
  Msg message;
  SPIRL_RETURN_IF_ERROR(ParseTextInto(text, source_name, &message));
  return message;
}

// Reads and parses the file at `path` (NotFound if missing).
template <class Msg>
StatusOr<Msg> LoadTextConfig(const std::string& path) {
  SPIRL_ASSIGN_OR_RETURN(std::string text, io::ReadFile(path));
  return ParseTextConfig<Msg>(text, path);
}

// LoadTextConfig, then `validate(&config)` (a `Status(Msg*)` that fills defaults and checks);
// validation errors are prefixed with the path.
template <class Msg, class Validate>
StatusOr<Msg> LoadAndValidateTextConfig(const std::string& path, Validate validate) {
  SPIRL_ASSIGN_OR_RETURN(Msg config, LoadTextConfig<Msg>(path));
  SPIRL_RETURN_IF_ERROR(Status(validate(&config)).WithContext(path));
  return config;
}

// Text format of `message`, one field per line, as a .pbtxt file would hold it.
std::string PrintTextConfig(const google::protobuf::Message& message);

// The fields in which `given` differs from `stored` (same message type), one per difference,
// joined by "; " (e.g. "modified: agent.tau: 0.005 -> 0.5"); empty when they are equal. For
// errors that refuse a changed config, such as a --resume with another config than the run's.
std::string DescribeConfigDifferences(const google::protobuf::Message& stored,
                                      const google::protobuf::Message& given);

// Writes PrintTextConfig(message) to `path` atomically (e.g. the resolved config of a run).
Status SaveTextConfig(const std::string& path, const google::protobuf::Message& message);

}  // namespace spirl::config
