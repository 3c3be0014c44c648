#include "envs/block_stack/png_image.h"

#include <dlfcn.h>

#include <algorithm>
#include <array>

#include "common/io/atomic_file.h"

namespace spirl::envs {
namespace {

uint32_t Crc32(const uint8_t* data, size_t n, uint32_t crc = 0) {
  static const std::array<uint32_t, 256> table = [] {
    std::array<uint32_t, 256> t{};
    for (uint32_t i = 0; i < 256; ++i) {
      uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
      t[i] = c;
    }
    return t;
  }();
  crc = ~crc;
  for (size_t i = 0; i < n; ++i) crc = table[(crc ^ data[i]) & 0xFF] ^ (crc >> 8);
  return ~crc;
}

void PutU32(std::string* out, uint32_t v) {
  for (int s = 24; s >= 0; s -= 8) out->push_back(static_cast<char>((v >> s) & 0xFF));
}

void PutChunk(std::string* out, const char* type, const std::string& body) {
  PutU32(out, static_cast<uint32_t>(body.size()));
  std::string typed = std::string(type, 4) + body;
  out->append(typed);
  PutU32(out, Crc32(reinterpret_cast<const uint8_t*>(typed.data()), typed.size()));
}

// A zlib stream of `raw`: zlib's compress2 when libz.so.1 loads, else stored blocks.
std::string Zlib(const std::string& raw) {
  using Compress2 = int (*)(uint8_t*, unsigned long*, const uint8_t*, unsigned long, int);
  static Compress2 compress2 = [] {
    void* lib = dlopen("libz.so.1", RTLD_NOW | RTLD_LOCAL);
    return lib ? reinterpret_cast<Compress2>(dlsym(lib, "compress2")) : nullptr;
  }();
  if (compress2 != nullptr) {
    unsigned long size = raw.size() + raw.size() / 1000 + 64;
    std::string out(size, '\0');
    if (compress2(reinterpret_cast<uint8_t*>(out.data()), &size,
                  reinterpret_cast<const uint8_t*>(raw.data()), raw.size(), 6) == 0) {
      out.resize(size);
      return out;
    }
  }
  std::string out = "\x78\x01";
  for (size_t pos = 0; pos == 0 || pos < raw.size(); pos += 65535) {
    const size_t n = std::min<size_t>(65535, raw.size() - pos);
    out.push_back(pos + n >= raw.size() ? 1 : 0);
    out.push_back(static_cast<char>(n & 0xFF));
    out.push_back(static_cast<char>(n >> 8));
    out.push_back(static_cast<char>(~n & 0xFF));
    out.push_back(static_cast<char>((~n >> 8) & 0xFF));
    out.append(raw, pos, n);
    if (raw.empty()) break;
  }
  uint32_t a = 1, b = 0;  // Adler-32
  for (unsigned char c : raw) {
    a = (a + c) % 65521;
    b = (b + a) % 65521;
  }
  PutU32(&out, (b << 16) | a);
  return out;
}

}  // namespace

void Blit(const RgbImage& tile, int x, int y, RgbImage* canvas) {
  for (int r = 0; r < tile.height; ++r) {
    const int cy = y + r;
    if (cy < 0 || cy >= canvas->height) continue;
    for (int c = 0; c < tile.width; ++c) {
      const int cx = x + c;
      if (cx < 0 || cx >= canvas->width) continue;
      std::copy_n(tile.at(c, r), 3, canvas->at(cx, cy));
    }
  }
}

std::string EncodePng(const RgbImage& image) {
  std::string raw;
  raw.reserve(size_t(image.height) * (1 + size_t(image.width) * 3));
  for (int r = 0; r < image.height; ++r) {
    raw.push_back('\0');  // filter: none
    raw.append(reinterpret_cast<const char*>(image.at(0, r)), size_t(image.width) * 3);
  }
  std::string png = "\x89PNG\r\n\x1a\n";
  std::string header;
  PutU32(&header, static_cast<uint32_t>(image.width));
  PutU32(&header, static_cast<uint32_t>(image.height));
  header += std::string("\x08\x02\x00\x00\x00", 5);  // 8-bit RGB, deflate, no interlace
  PutChunk(&png, "IHDR", header);
  PutChunk(&png, "IDAT", Zlib(raw));
  PutChunk(&png, "IEND", "");
  return png;
}

Status WritePng(const std::string& path, const RgbImage& image) {
  if (image.width <= 0 || image.height <= 0 ||
      image.pixels.size() != size_t(image.width) * image.height * 3) {
    return InvalidArgumentError("WritePng: empty or inconsistent image for " + path);
  }
  return io::WriteFileAtomically(path, EncodePng(image));
}

}  // namespace spirl::envs
