#include "common/config/text_config.h"

#include <google/protobuf/io/tokenizer.h>
#include <google/protobuf/text_format.h>
#include <google/protobuf/util/message_differencer.h>

#include <vector>

namespace spirl::config {
namespace {

// Records parser errors and warnings as "source:LINE:COL: message" with 1-based numbers.
class TextErrorCollector : public google::protobuf::io::ErrorCollector {
 public:
  explicit TextErrorCollector(std::string_view source) : source_(source) {}

  void AddError(int line, google::protobuf::io::ColumnNumber column,
                const std::string& message) override {
    Record(line, column, message);
  }
  // Warnings (e.g. about deprecated syntax) are treated as errors: configs must be exact.
  void AddWarning(int line, google::protobuf::io::ColumnNumber column,
                  const std::string& message) override {
    Record(line, column, message);
  }

  const std::vector<std::string>& errors() const { return errors_; }

 private:
  void Record(int line, int column, const std::string& message) {
    std::string where = source_;
    if (line >= 0) {
      where.append(":").append(std::to_string(line + 1));
      where.append(":").append(std::to_string(column + 1));
    }
    errors_.push_back(where + ": " + message);
  }

  std::string source_;
  std::vector<std::string> errors_;
};

}  // namespace

Status ParseTextInto(std::string_view text, std::string_view source_name,
                     google::protobuf::Message* message) {
  TextErrorCollector collector(source_name);
  google::protobuf::TextFormat::Parser parser;
  parser.RecordErrorsTo(&collector);
  parser.AllowUnknownField(false);
  parser.AllowUnknownExtension(false);
  parser.AllowFieldNumber(false);
  parser.AllowCaseInsensitiveField(false);
  const bool parsed = parser.ParseFromString(std::string(text), message);
  if (parsed && collector.errors().empty()) return OkStatus();
  std::string joined;
  for (const std::string& error : collector.errors()) {
    if (!joined.empty()) joined += "; ";
    joined += error;
  }
  if (joined.empty()) joined = std::string(source_name) + ": cannot parse as text format";
  return InvalidArgumentError(std::move(joined));
}

std::string PrintTextConfig(const google::protobuf::Message& message) {
  std::string text;
  google::protobuf::TextFormat::Printer printer;
  printer.SetUseUtf8StringEscaping(true);
  printer.PrintToString(message, &text);
  return text;
}

std::string DescribeConfigDifferences(const google::protobuf::Message& stored,
                                      const google::protobuf::Message& given) {
  std::string differences;
  {
    // The reporter writes into `differences` through a buffered stream that is complete only
    // once the differencer (which owns the reporter) is destroyed.
    google::protobuf::util::MessageDifferencer differencer;
    differencer.ReportDifferencesToString(&differences);
    differencer.Compare(stored, given);
  }
  while (!differences.empty() && differences.back() == '\n') differences.pop_back();
  std::string joined;
  for (const char c : differences) joined += c == '\n' ? std::string("; ") : std::string(1, c);
  return joined;
}

Status SaveTextConfig(const std::string& path, const google::protobuf::Message& message) {
  return io::WriteFileAtomically(path, PrintTextConfig(message));
}

}  // namespace spirl::config
