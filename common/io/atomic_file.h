#pragma once
// Whole-file reads and crash-safe whole-file writes: a reader of `path` sees either the old
// file or the complete new one, never a partial write, even across a crash or power loss.

#include <string>
#include <string_view>

#include "common/status.h"

namespace spirl::io {

// Writes `bytes` to a fresh temporary file in the directory of `path`, fsyncs it, renames it
// over `path` and fsyncs the directory. On error the temporary file is removed and `path` is
// untouched. The file gets mode 0644. Errors name the path and the errno text.
Status WriteFileAtomically(const std::string& path, std::string_view bytes);

// Returns the whole contents of `path`. kNotFound when it does not exist; an error too when
// it is a directory.
StatusOr<std::string> ReadFile(const std::string& path);

// Renames `from` to `to` (replacing `to`) and fsyncs the directory of `to`, so the rename
// survives a crash. `from` must already be fsynced. Both must be on the same file system.
Status RenameDurably(const std::string& from, const std::string& to);

// Flushes the directory entry changes of the directory holding `path` to disk.
Status SyncParentDirectory(const std::string& path);

// Writes all of `size` bytes to `fd`, retrying on EINTR and short writes. `path` names the
// file in errors.
Status WriteAll(int fd, const void* data, size_t size, std::string_view path);

}  // namespace spirl::io
