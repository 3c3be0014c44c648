// Animated GIF encoding: a small independent decoder reads the frames back.
#include <gtest/gtest.h>

#include <random>
#include <string>
#include <vector>

#include "envs/block_stack/gif_image.h"

namespace spirl::envs {
namespace {

int U16(const std::string& s, size_t at) { return uint8_t(s[at]) | (uint8_t(s[at + 1]) << 8); }

// Decodes the LZW image data starting at `pos` (after the image descriptor); advances pos.
std::vector<uint8_t> DecodeImageData(const std::string& s, size_t* pos) {
  const int min_size = uint8_t(s[(*pos)++]);
  std::string data;
  while (uint8_t n = uint8_t(s[(*pos)++])) {
    data.append(s, *pos, n);
    *pos += n;
  }
  const int clear = 1 << min_size, end = clear + 1;
  std::vector<std::vector<uint8_t>> table;
  auto reset = [&] {
    table.assign(clear + 2, {});
    for (int i = 0; i < clear; ++i) table[i] = {static_cast<uint8_t>(i)};
  };
  reset();
  int code_size = min_size + 1, prev = -1;
  size_t bit = 0;
  std::vector<uint8_t> out;
  while (bit + code_size <= data.size() * 8) {
    int code = 0;
    for (int b = 0; b < code_size; ++b, ++bit)
      code |= ((uint8_t(data[bit / 8]) >> (bit % 8)) & 1) << b;
    if (code == clear) {
      reset();
      code_size = min_size + 1;
      prev = -1;
      continue;
    }
    if (code == end) break;
    std::vector<uint8_t> entry;
    if (prev < 0) {
      entry = table.at(code);
    } else {
      if (code < static_cast<int>(table.size())) {
        entry = table[code];
        std::vector<uint8_t> added = table[prev];
        added.push_back(entry[0]);
        table.push_back(added);
      } else {
        entry = table[prev];
        entry.push_back(table[prev][0]);
        table.push_back(entry);
      }
      if (static_cast<int>(table.size()) == (1 << code_size) && code_size < 12) ++code_size;
    }
    out.insert(out.end(), entry.begin(), entry.end());
    prev = code;
  }
  return out;
}

// Palette indices of every frame of a GIF written by EncodeGif.
std::vector<std::vector<uint8_t>> DecodeFrames(const std::string& gif, int* w, int* h) {
  *w = U16(gif, 6);
  *h = U16(gif, 8);
  size_t pos = 13 + 768 + 19;  // header, screen descriptor, palette, loop extension
  std::vector<std::vector<uint8_t>> frames;
  while (pos < gif.size() && gif[pos] != '\x3B') {
    pos += 8;   // graphic control extension
    pos += 10;  // image descriptor
    frames.push_back(DecodeImageData(gif, &pos));
  }
  return frames;
}

TEST(BlockStackGifTest, DecodedFramesMatchThePaletteIndicesOfTheImages) {
  std::mt19937_64 rng(2);
  std::vector<RgbImage> frames;
  for (int f = 0; f < 3; ++f) {
    RgbImage image(97, 61, 30);
    // Flat areas (long LZW runs) plus noise (a table that fills and clears).
    for (int y = 0; y < image.height; ++y) {
      for (int x = 0; x < image.width; ++x) {
        uint8_t* p = image.at(x, y);
        if (f == 2 || (x + y * 3) % 7 == 0) {
          p[0] = static_cast<uint8_t>(rng());
          p[1] = static_cast<uint8_t>(rng());
          p[2] = static_cast<uint8_t>(rng());
        } else if (x > 40) {
          p[0] = 230;
        }
      }
    }
    frames.push_back(image);
  }
  const std::string gif = EncodeGif(frames, 8);
  ASSERT_EQ(gif.substr(0, 6), "GIF89a");
  EXPECT_EQ(gif.back(), '\x3B');
  int w = 0, h = 0;
  const std::vector<std::vector<uint8_t>> decoded = DecodeFrames(gif, &w, &h);
  EXPECT_EQ(w, 97);
  EXPECT_EQ(h, 61);
  ASSERT_EQ(decoded.size(), 3u);
  for (int f = 0; f < 3; ++f) {
    ASSERT_EQ(decoded[f].size(), size_t(97) * 61) << "frame " << f;
    for (size_t p = 0; p < decoded[f].size(); ++p) {
      ASSERT_EQ(decoded[f][p], GifPaletteIndex(&frames[f].pixels[p * 3]))
          << "frame " << f << " pixel " << p;
    }
  }
}

TEST(BlockStackGifTest, RejectsNoFramesAndFramesOfDifferentSizes) {
  EXPECT_FALSE(WriteGif("/tmp/unused.gif", {}, 5).ok());
  EXPECT_FALSE(WriteGif("/tmp/unused.gif", {RgbImage(4, 4), RgbImage(5, 4)}, 5).ok());
}

}  // namespace
}  // namespace spirl::envs
