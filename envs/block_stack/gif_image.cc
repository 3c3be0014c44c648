#include "envs/block_stack/gif_image.h"

#include <unordered_map>

#include "common/io/atomic_file.h"

namespace spirl::envs {
namespace {

constexpr int kLevelsR = 6, kLevelsG = 7, kLevelsB = 6;  // 252 colours
constexpr int kMinCodeSize = 8;                          // 256-entry palette
constexpr int kClearCode = 1 << kMinCodeSize, kEndCode = kClearCode + 1;
constexpr int kMaxCode = 4095;

int Level(uint8_t v, int levels) { return (v * (levels - 1) + 127) / 255; }

// Packs variable-width codes LSB first, then cuts them into GIF sub-blocks.
class CodeWriter {
 public:
  void Write(int code, int bits) {
    accumulator_ |= static_cast<uint32_t>(code) << count_;
    count_ += bits;
    while (count_ >= 8) {
      bytes_.push_back(static_cast<char>(accumulator_ & 0xFF));
      accumulator_ >>= 8;
      count_ -= 8;
    }
  }
  void FlushTo(std::string* out) {
    if (count_ > 0) bytes_.push_back(static_cast<char>(accumulator_ & 0xFF));
    for (size_t pos = 0; pos < bytes_.size(); pos += 255) {
      const size_t n = std::min<size_t>(255, bytes_.size() - pos);
      out->push_back(static_cast<char>(n));
      out->append(bytes_, pos, n);
    }
    out->push_back('\0');
  }

 private:
  std::string bytes_;
  uint32_t accumulator_ = 0;
  int count_ = 0;
};

void PutU16(std::string* out, int v) {
  out->push_back(static_cast<char>(v & 0xFF));
  out->push_back(static_cast<char>((v >> 8) & 0xFF));
}

// LZW image data of one frame's palette indices.
void EncodeIndices(const std::vector<uint8_t>& indices, std::string* out) {
  out->push_back(static_cast<char>(kMinCodeSize));
  CodeWriter writer;
  std::unordered_map<uint32_t, int> table;
  table.reserve(8192);
  int code_size = kMinCodeSize + 1;
  int last_code = kEndCode;  // the most recently added table entry
  writer.Write(kClearCode, code_size);
  int prefix = indices[0];
  for (size_t k = 1; k < indices.size(); ++k) {
    const uint32_t key = (static_cast<uint32_t>(prefix) << 8) | indices[k];
    auto found = table.find(key);
    if (found != table.end()) {
      prefix = found->second;
      continue;
    }
    writer.Write(prefix, code_size);
    table.emplace(key, ++last_code);
    if (last_code >= (1 << code_size)) ++code_size;
    if (last_code == kMaxCode) {  // table full: start over
      writer.Write(kClearCode, code_size);
      table.clear();
      code_size = kMinCodeSize + 1;
      last_code = kEndCode;
    }
    prefix = indices[k];
  }
  writer.Write(prefix, code_size);
  writer.Write(kEndCode, code_size);
  writer.FlushTo(out);
}

}  // namespace

int GifPaletteIndex(const uint8_t* rgb) {
  return (Level(rgb[0], kLevelsR) * kLevelsG + Level(rgb[1], kLevelsG)) * kLevelsB +
         Level(rgb[2], kLevelsB);
}

std::string EncodeGif(const std::vector<RgbImage>& frames, int delay_cs) {
  SPIRL_CHECK(!frames.empty(), "EncodeGif needs frames");
  const int w = frames[0].width, h = frames[0].height;
  std::string gif = "GIF89a";
  PutU16(&gif, w);
  PutU16(&gif, h);
  gif += std::string("\xF7\x00\x00", 3);  // global 256-colour table, background 0
  for (int i = 0; i < 256; ++i) {
    const int r = i / (kLevelsG * kLevelsB), g = (i / kLevelsB) % kLevelsG, b = i % kLevelsB;
    const bool used = i < kLevelsR * kLevelsG * kLevelsB;
    gif.push_back(static_cast<char>(used ? r * 255 / (kLevelsR - 1) : 0));
    gif.push_back(static_cast<char>(used ? g * 255 / (kLevelsG - 1) : 0));
    gif.push_back(static_cast<char>(used ? b * 255 / (kLevelsB - 1) : 0));
  }
  gif += std::string("\x21\xFF\x0BNETSCAPE2.0\x03\x01\x00\x00\x00", 19);  // loop forever
  std::vector<uint8_t> indices(size_t(w) * h);
  for (const RgbImage& frame : frames) {
    SPIRL_CHECK(frame.width == w && frame.height == h, "GIF frames differ in size");
    gif += std::string("\x21\xF9\x04\x04", 4);  // graphic control: keep the frame
    PutU16(&gif, delay_cs);
    gif += std::string("\x00\x00", 2);
    gif.push_back('\x2C');
    PutU16(&gif, 0);
    PutU16(&gif, 0);
    PutU16(&gif, w);
    PutU16(&gif, h);
    gif.push_back('\0');
    for (size_t p = 0; p < indices.size(); ++p)
      indices[p] = static_cast<uint8_t>(GifPaletteIndex(&frame.pixels[p * 3]));
    EncodeIndices(indices, &gif);
  }
  gif.push_back('\x3B');
  return gif;
}

Status WriteGif(const std::string& path, const std::vector<RgbImage>& frames, int delay_cs) {
  if (frames.empty()) return InvalidArgumentError("WriteGif: no frames for " + path);
  for (const RgbImage& f : frames) {
    if (f.width != frames[0].width || f.height != frames[0].height || f.width <= 0 ||
        f.height <= 0 || f.pixels.size() != size_t(f.width) * f.height * 3) {
      return InvalidArgumentError("WriteGif: frames of different or empty sizes for " + path);
    }
  }
  return io::WriteFileAtomically(path, EncodeGif(frames, delay_cs));
}

}  // namespace spirl::envs
