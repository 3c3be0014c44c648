#pragma once
// RGB images and their PNG encoding (8-bit truecolour, no interlace). Deflate comes from
// zlib loaded at run time (dlopen "libz.so.1"); without it the image is stored uncompressed
// (still a valid PNG). Pure functions; safe from any thread.

#include <cstdint>
#include <string>
#include <vector>

#include "common/status.h"

namespace spirl::envs {

// Row-major 8-bit RGB pixels, top row first.
struct RgbImage {
  int width = 0;
  int height = 0;
  std::vector<uint8_t> pixels;  // width * height * 3

  RgbImage() = default;
  RgbImage(int w, int h, uint8_t fill = 255)
      : width(w), height(h), pixels(size_t(w) * h * 3, fill) {}
  uint8_t* at(int x, int y) { return &pixels[(size_t(y) * width + x) * 3]; }
  const uint8_t* at(int x, int y) const { return &pixels[(size_t(y) * width + x) * 3]; }
};

// Copies `tile` into `canvas` with its top-left corner at (x, y); clipped at the edges.
void Blit(const RgbImage& tile, int x, int y, RgbImage* canvas);

// The PNG file bytes of `image`.
std::string EncodePng(const RgbImage& image);

// Writes `image` as PNG to `path` (atomically); kInvalidArgument for an empty image.
Status WritePng(const std::string& path, const RgbImage& image);

}  // namespace spirl::envs
