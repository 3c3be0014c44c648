#include "common/net/curve_keys.h"

#include <sys/stat.h>
#include <zmq.h>

#include <cstring>
#include <sstream>
#include <vector>

#include "common/io/atomic_file.h"

namespace spirl::net {
namespace {

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    while (!line.empty() && (line.back() == '\r' || line.back() == ' ')) line.pop_back();
    if (!line.empty() && line[0] != '#') lines.push_back(line);
  }
  return lines;
}

}  // namespace

bool IsZ85Key(const std::string& key) {
  static const char* const kAlphabet =
      "0123456789abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ.-:+=^!/*?&<>()[]{}@%$#";
  if (key.size() != 40) return false;
  for (char c : key) {
    if (std::strchr(kAlphabet, c) == nullptr) return false;
  }
  return true;
}

StatusOr<CurveKeyPair> GenerateCurveKeyPair() {
  char pub[41] = {}, sec[41] = {};
  if (zmq_curve_keypair(pub, sec) != 0) {
    return InternalError(std::string("cannot make a CURVE key pair: ") + zmq_strerror(zmq_errno()));
  }
  return CurveKeyPair{pub, sec};
}

Status WriteCurveKeyFiles(const std::string& dir, const std::string& name,
                          const CurveKeyPair& keys) {
  if (name.empty() || name.find('/') != std::string::npos) {
    return InvalidArgumentError("key name '" + name + "' must be non-empty and have no '/'");
  }
  const std::string pub = dir + "/" + name + ".pub", key = dir + "/" + name + ".key";
  SPIRL_RETURN_IF_ERROR(
      io::WriteFileAtomically(pub, "# spirl CURVE public key\n" + keys.public_key + "\n"));
  SPIRL_RETURN_IF_ERROR(io::WriteFileAtomically(
      key, "# spirl CURVE key pair: public, then secret. Keep this file private.\n" +
               keys.public_key + "\n" + keys.secret_key + "\n"));
  if (::chmod(key.c_str(), 0600) != 0) return InternalError("cannot make " + key + " private");
  return OkStatus();
}

StatusOr<CurveKeyPair> ReadCurveKeyFile(const std::string& path) {
  SPIRL_ASSIGN_OR_RETURN(std::string text, io::ReadFile(path));
  std::vector<std::string> lines = Lines(text);
  if (lines.size() < 2 || !IsZ85Key(lines[0]) || !IsZ85Key(lines[1])) {
    return InvalidArgumentError(path +
                                ": not a spirl key file (expected a public and a secret Z85 key, "
                                "40 characters each; make one with `spirl keygen`)");
  }
  return CurveKeyPair{lines[0], lines[1]};
}

StatusOr<std::string> ReadCurvePublicKey(const std::string& path) {
  SPIRL_ASSIGN_OR_RETURN(std::string text, io::ReadFile(path));
  std::vector<std::string> lines = Lines(text);
  if (lines.empty() || !IsZ85Key(lines[0])) {
    return InvalidArgumentError(path +
                                ": not a public key file (expected one Z85 key of 40 characters)");
  }
  return lines[0];
}

}  // namespace spirl::net
