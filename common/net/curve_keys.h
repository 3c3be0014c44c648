#pragma once
// CURVE key pairs (ZeroMQ's elliptic-curve encryption and authentication) and their files, as
// `spirl keygen` writes them: NAME.pub holds the public key, NAME.key the public then the
// secret key (one Z85 line each, 40 characters; mode 0600).

#include <string>

#include "common/status.h"

namespace spirl::net {

struct CurveKeyPair {
  std::string public_key;  // Z85, 40 characters
  std::string secret_key;  // Z85, 40 characters
};

// Errors: Internal if libzmq was built without CURVE.
StatusOr<CurveKeyPair> GenerateCurveKeyPair();

// Writes <dir>/<name>.pub and <dir>/<name>.key (0600) atomically. Errors: InvalidArgument for
// a name with a '/', Internal for I/O.
Status WriteCurveKeyFiles(const std::string& dir, const std::string& name,
                          const CurveKeyPair& keys);

// Reads a NAME.key file (both keys). Errors: NotFound, InvalidArgument naming the file when a
// key is not 40 Z85 characters.
StatusOr<CurveKeyPair> ReadCurveKeyFile(const std::string& path);
// Reads a NAME.pub file (its first line).
StatusOr<std::string> ReadCurvePublicKey(const std::string& path);

// True for a 40-character Z85 string (what ZeroMQ accepts as a text key).
bool IsZ85Key(const std::string& key);

}  // namespace spirl::net
