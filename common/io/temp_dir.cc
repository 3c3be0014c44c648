#include "common/io/temp_dir.h"

#include <stdlib.h>

#include <cerrno>
#include <cstdlib>
#include <filesystem>
#include <vector>

#include "common/io/errno_status.h"

namespace spirl::io {

StatusOr<TempDirectory> TempDirectory::Create(std::string_view prefix, std::string base) {
  if (base.empty()) {
    const char* env = std::getenv("TMPDIR");
    base = (env != nullptr && env[0] != '\0') ? env : "/tmp";
  }
  while (base.size() > 1 && base.back() == '/') base.pop_back();
  std::string pattern = base + "/" + std::string(prefix) + "XXXXXX";
  std::vector<char> name(pattern.begin(), pattern.end());
  name.push_back('\0');
  if (::mkdtemp(name.data()) == nullptr) return ErrnoError("mkdtemp", pattern, errno);
  return TempDirectory(std::string(name.data()));
}

TempDirectory::TempDirectory(TempDirectory&& other) noexcept : path_(std::move(other.path_)) {
  other.path_.clear();
}

TempDirectory& TempDirectory::operator=(TempDirectory&& other) noexcept {
  if (this != &other) {
    Remove();
    path_ = std::move(other.path_);
    other.path_.clear();
  }
  return *this;
}

TempDirectory::~TempDirectory() { Remove(); }

std::string TempDirectory::File(std::string_view name) const {
  return path_ + "/" + std::string(name);
}

void TempDirectory::Remove() {
  if (path_.empty()) return;
  std::error_code ignored;
  std::filesystem::remove_all(path_, ignored);
  path_.clear();
}

}  // namespace spirl::io
