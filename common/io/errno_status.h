#pragma once
// Turns a failed POSIX call into a Status that names the operation, the path and the errno
// text, e.g. "open data/x.spirlds: No such file or directory".

#include <string>
#include <string_view>

#include "common/status.h"

namespace spirl::io {

// Maps ENOENT/ENOTDIR to kNotFound, ENOSPC/EDQUOT to kResourceExhausted, EACCES/EPERM/EROFS
// to kFailedPrecondition and everything else to kInternal.
Status ErrnoError(std::string_view operation, std::string_view path, int error_number);

}  // namespace spirl::io
