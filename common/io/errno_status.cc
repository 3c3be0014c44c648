#include "common/io/errno_status.h"

#include <cerrno>
#include <cstring>

namespace spirl::io {

Status ErrnoError(std::string_view operation, std::string_view path, int error_number) {
  std::string message;
  message.append(operation).append(" ").append(path).append(": ");
  message.append(std::strerror(error_number));
  switch (error_number) {
    case ENOENT:
    case ENOTDIR:
      return NotFoundError(std::move(message));
    case ENOSPC:
    case EDQUOT:
      return ResourceExhaustedError(std::move(message));
    case EACCES:
    case EPERM:
    case EROFS:
      return FailedPreconditionError(std::move(message));
    default:
      return InternalError(std::move(message));
  }
}

}  // namespace spirl::io
