#pragma once
// Animated GIF encoding of RGB frames (GIF89a, looping): a fixed 6 x 7 x 6 colour-cube
// palette and LZW, written here so no image library is needed. Pure functions; safe from
// any thread.

#include <string>
#include <vector>

#include "common/status.h"
#include "envs/block_stack/png_image.h"

namespace spirl::envs {

// Palette index of an RGB colour (nearest level of the colour cube per channel).
int GifPaletteIndex(const uint8_t* rgb);

// The GIF file bytes: every frame the first one's size, shown `delay_cs` hundredths of a
// second each, looping forever. The frames must not be empty.
std::string EncodeGif(const std::vector<RgbImage>& frames, int delay_cs);

// Writes EncodeGif(frames, delay_cs) to `path` atomically; kInvalidArgument for no frames
// or frames of different sizes.
Status WriteGif(const std::string& path, const std::vector<RgbImage>& frames, int delay_cs);

}  // namespace spirl::envs
