#include "common/config/config_errors.h"

#include <cstdio>

namespace spirl::config {

ConfigErrors::ConfigErrors() : errors_(std::make_shared<std::vector<std::string>>()) {}

ConfigErrors ConfigErrors::Nested(std::string_view field) const {
  return ConfigErrors(errors_, prefix_ + std::string(field) + ".");
}

void ConfigErrors::Add(std::string_view field, std::string_view what) const {
  errors_->push_back(prefix_ + std::string(field) + ": " + std::string(what));
}

bool ConfigErrors::RequireNonEmpty(std::string_view field, std::string_view value) const {
  if (!value.empty()) return true;
  Add(field, "must not be empty");
  return false;
}

bool ConfigErrors::RequireOneOf(std::string_view field, std::string_view value,
                                std::initializer_list<std::string_view> choices) const {
  std::string list;
  for (std::string_view choice : choices) {
    if (value == choice) return true;
    if (!list.empty()) list += "|";
    list += choice;
  }
  Add(field, "must be one of " + list + ", got \"" + std::string(value) + "\"");
  return false;
}

Status ConfigErrors::ToStatus() const {
  if (errors_->empty()) return OkStatus();
  std::string message = "invalid config: ";
  for (size_t i = 0; i < errors_->size(); ++i) {
    if (i > 0) message += "; ";
    message += (*errors_)[i];
  }
  return InvalidArgumentError(std::move(message));
}

std::string ConfigErrors::FormatDouble(double value) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.6g", value);
  return buffer;
}

}  // namespace spirl::config
