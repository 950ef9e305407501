// Image: float32 pixels, row 0 at the top, row-major, channels interleaved. Renderers return the
// mode's scalar image: 1 channel of column density (input units: mass / length²) for `column`,
// 4 channels RGBA for dvr/iso/mixed (premultiplied colour, A = 1 − transmittance).
#pragma once

#include <array>
#include <string>
#include <vector>

#include "formats/atomic_file.h"

namespace sphstream::runtime {

struct Image {
  int width = 0, height = 0, channels = 1;
  std::vector<float> pixels;

  Image() = default;
  Image(int w, int h, int c) : width(w), height(h), channels(c), pixels(std::size_t(w) * h * c) {}
  float& at(int col, int row, int c = 0) {
    return pixels[(std::size_t(row) * width + col) * channels + c];
  }
  float at(int col, int row, int c = 0) const {
    return pixels[(std::size_t(row) * width + col) * channels + c];
  }
};

// Image files are written to a temporary name, flushed and renamed, so a failed write leaves
// nothing at `path`; FileWrite::InPlace writes `path` itself, staged by the caller
// (formats/atomic_file.h).
using formats::FileWrite;

// NumPy .npy, float32, shape (H, W) for one channel or (H, W, C).
void write_npy(const std::string& path, const Image& image, FileWrite how = FileWrite::Atomic);
Image read_npy(const std::string& path);  // the inverse, for tests and tools

// ‖a − ref‖₂ / ‖ref‖₂ over all pixels and channels, in double (‖a − ref‖₂ when ref is 0): the
// error figure tests, benchmarks and `sphstream compare` quote. Shapes must match.
double relative_l2(const Image& a, const Image& reference);

// Index of the first NaN or infinite value in image.pixels, or pixels.size() when there is none.
std::size_t first_non_finite(const Image& image);

// The image as people see it, 8-bit RGB rows from the top: a 1-channel image (column density) is
// mapped through log10 over [max·1e-4, max] (or [lo, hi] when given: `--range`; a lo or hi that
// is <= 0 or NaN is the automatic one) and the colours
// of `colours`, a transfer-function spec (`--tf`: a colormap name or JSON; "auto": viridis; its
// opacity is not used); pixels <= 0 are black. RGBA is composited over black. write_png writes
// this; `sphstream view` displays it.
std::vector<unsigned char> to_rgb8(const Image& image, double lo = 0.0, double hi = 0.0,
                                   const std::string& colours = "auto");
// The range [lo, hi] to_rgb8 maps a 1-channel image over for the lo, hi given.
std::array<double, 2> column_colour_range(const Image& image, double lo = 0.0, double hi = 0.0);
void write_png(const std::string& path, const Image& image, double lo = 0.0, double hi = 0.0,
               const std::string& colours = "auto", FileWrite how = FileWrite::Atomic);

}  // namespace sphstream::runtime
