#pragma once

#include <cstdint>
#include <filesystem>
#include <vector>

namespace stiffmap::output {

struct Rgb {
  std::uint8_t r = 0, g = 0, b = 0;
  friend bool operator==(const Rgb&, const Rgb&) = default;
};

// 8-bit RGBA pixels, rows top to bottom.
struct Image {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> rgba;

  Rgb at(int x, int y) const {
    const std::size_t i = (static_cast<std::size_t>(y) * width + x) * 4;
    return {rgba[i], rgba[i + 1], rgba[i + 2]};
  }
};

// Writes an 8-bit RGB PNG (alpha dropped) with write_file_durably. Throws std::runtime_error on
// failure.
void write_png(const Image& image, const std::filesystem::path& path);

// `size` bytes at `path`, whole or not at all and durable: a temporary file in the same folder,
// fsynced, renamed over `path`, then the folder fsynced (as io::write_file_atomically, which this
// layer cannot include). Throws std::runtime_error naming the file and the cause.
void write_file_durably(const std::filesystem::path& path, const void* data, std::size_t size);

// Encodes to PNG bytes in memory (same encoding as write_png).
std::vector<std::uint8_t> encode_png(const Image& image);

// Decodes any 8-bit PNG to RGBA. Throws std::runtime_error on failure.
Image read_png(const std::filesystem::path& path);

}  // namespace stiffmap::output
