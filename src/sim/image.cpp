#include "trajcat/sim/image.h"

#include <png.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <memory>

#include "trajcat/core/atomic_file.h"
#include "trajcat/core/error.h"

namespace trajcat::sim {
namespace {

struct FileCloser {
  void operator()(std::FILE* f) const { std::fclose(f); }
};

/// png_struct + png_info, destroyed together.
class PngWriter {
 public:
  PngWriter() {
    png_ = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
    if (png_) info_ = png_create_info_struct(png_);
  }
  ~PngWriter() { png_destroy_write_struct(&png_, info_ ? &info_ : nullptr); }
  PngWriter(const PngWriter&) = delete;
  PngWriter& operator=(const PngWriter&) = delete;
  bool valid() const { return png_ && info_; }
  png_structp png() const { return png_; }
  png_infop info() const { return info_; }

 private:
  png_structp png_ = nullptr;
  png_infop info_ = nullptr;
};

/// libpng reports errors by longjmp; keep every C++ object with a destructor out of this frame.
bool encode(std::FILE* file, const Image& image, png_structp png, png_infop info) {
  if (setjmp(png_jmpbuf(png))) return false;
  png_init_io(png, file);
  png_set_IHDR(png, info, static_cast<png_uint_32>(image.width),
               static_cast<png_uint_32>(image.height), 8, PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  for (int y = 0; y < image.height; ++y) {
    png_write_row(png, image.rgb.data() + static_cast<size_t>(y) * image.width * 3);
  }
  png_write_end(png, nullptr);
  return true;
}

}  // namespace

Image tile_images(const std::vector<Image>& images, int columns) {
  TRAJCAT_CHECK(!images.empty() && columns > 0, "tile_images: {} images in {} columns",
                images.size(), columns);
  const int w = images.front().width;
  const int h = images.front().height;
  const int n = static_cast<int>(images.size());
  const int rows = (n + columns - 1) / columns;
  const int cols = std::min(columns, n);
  Image sheet;
  sheet.width = cols * w;
  sheet.height = rows * h;
  sheet.rgb.assign(static_cast<size_t>(sheet.width) * sheet.height * 3, 0);
  for (int i = 0; i < n; ++i) {
    const Image& img = images[static_cast<size_t>(i)];
    TRAJCAT_CHECK(img.width == w && img.height == h,
                  "tile_images: image {} is {}x{}, expected {}x{} like the first", i, img.width,
                  img.height, w, h);
    const int x0 = (i % columns) * w;
    const int y0 = (i / columns) * h;
    for (int y = 0; y < h; ++y) {
      std::memcpy(sheet.rgb.data() + (static_cast<size_t>(y0 + y) * sheet.width + x0) * 3,
                  img.rgb.data() + static_cast<size_t>(y) * w * 3, static_cast<size_t>(w) * 3);
    }
  }
  return sheet;
}

void write_png(const Image& image, const std::string& path) {
  TRAJCAT_CHECK(image.width > 0 && image.height > 0 &&
                    image.rgb.size() == static_cast<size_t>(image.width) * image.height * 3,
                "cannot write '{}': image {}x{} holds {} bytes, expected width·height·3", path,
                image.width, image.height, image.rgb.size());
  AtomicFile out(path);
  {
    std::unique_ptr<std::FILE, FileCloser> file(std::fopen(out.temp_path().c_str(), "wb"));
    TRAJCAT_CHECK(file != nullptr, "cannot open '{}' for writing", out.temp_path());
    PngWriter writer;
    TRAJCAT_CHECK(writer.valid(), "libpng could not allocate a writer for '{}'", path);
    TRAJCAT_CHECK(encode(file.get(), image, writer.png(), writer.info()),
                  "libpng failed while writing '{}'", path);
    TRAJCAT_CHECK(std::fflush(file.get()) == 0, "cannot write '{}' (disk full?)", path);
  }
  out.commit();
}

}  // namespace trajcat::sim
