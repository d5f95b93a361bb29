#pragma once
/// An 8-bit RGB image and PNG output.

#include <cstdint>
#include <string>
#include <vector>

namespace trajcat::sim {

struct Image {
  int width = 0;
  int height = 0;
  std::vector<uint8_t> rgb;  ///< height · width · 3 bytes, top row first
};

/// Lays equally sized images out in a grid, `columns` wide, row by row (a contact sheet);
/// empty cells are black. Throws trajcat::Error when the sizes differ or the list is empty.
Image tile_images(const std::vector<Image>& images, int columns);

/// Writes `image` as an 8-bit RGB PNG, atomically. Throws trajcat::Error naming the path.
void write_png(const Image& image, const std::string& path);

}  // namespace trajcat::sim
