#pragma once
// A uniquely named scratch directory that is removed, with its contents, on destruction.
// Meant for tests and for scratch space; not thread-safe to share while being destroyed.

#include <string>
#include <string_view>

#include "common/status.h"

namespace spirl::io {

// Owns a fresh directory made by mkdtemp under a base directory ($TMPDIR or /tmp by default).
class TempDirectory {
 public:
  // Creates "<base>/<prefix>XXXXXX". An empty base uses $TMPDIR, else /tmp.
  static StatusOr<TempDirectory> Create(std::string_view prefix = "spirl_", std::string base = "");

  TempDirectory(TempDirectory&& other) noexcept;
  TempDirectory& operator=(TempDirectory&& other) noexcept;
  TempDirectory(const TempDirectory&) = delete;
  TempDirectory& operator=(const TempDirectory&) = delete;
  ~TempDirectory();

  const std::string& path() const { return path_; }
  // Returns path() + "/" + name.
  std::string File(std::string_view name) const;

 private:
  explicit TempDirectory(std::string path) : path_(std::move(path)) {}
  void Remove();

  std::string path_;
};

}  // namespace spirl::io
