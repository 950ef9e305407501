// .npy and PNG output for runtime::Image.
#include <png.h>
#include <tbb/parallel_for.h>
#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <stdexcept>
#include <string>

#include "formats/atomic_file.h"
#include "runtime/core/colormap.h"
#include "runtime/core/image.h"
#include "runtime/core/transfer_function.h"

namespace sphstream::runtime {

void write_npy(const std::string& path, const Image& image, FileWrite how) {
  formats::AtomicFile file(path, how);
  {
    std::ofstream out(file.temp_path(), std::ios::binary);
    if (!out) throw std::runtime_error(path + ": cannot open for writing");
    std::string shape = std::to_string(image.height) + ", " + std::to_string(image.width);
    if (image.channels > 1) shape += ", " + std::to_string(image.channels);
    std::string header = "{'descr': '<f4', 'fortran_order': False, 'shape': (" + shape + "), }";
    // Magic (6) + version (2) + header length (2) + header, padded with spaces to a multiple of
    // 64 and terminated by '\n' (NPY format 1.0).
    const std::size_t total = 10 + header.size() + 1;
    header.append((64 - total % 64) % 64, ' ');
    header.push_back('\n');
    const unsigned short len = static_cast<unsigned short>(header.size());
    out.write("\x93NUMPY\x01\x00", 8);
    const char len_bytes[2] = {char(len & 0xff), char(len >> 8)};
    out.write(len_bytes, 2);
    out.write(header.data(), header.size());
    out.write(reinterpret_cast<const char*>(image.pixels.data()),
              std::streamsize(image.pixels.size() * sizeof(float)));
    if (!out) throw std::runtime_error(path + ": write failed");
  }
  file.commit();
}

Image read_npy(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot open");
  char magic[10];
  in.read(magic, 10);
  if (!in || std::memcmp(magic, "\x93NUMPY", 6) != 0) throw std::runtime_error(path + ": not .npy");
  const std::size_t len = (unsigned char)magic[8] | ((unsigned char)magic[9] << 8);
  std::string header(len, '\0');
  in.read(header.data(), std::streamsize(len));
  if (header.find("'<f4'") == std::string::npos)
    throw std::runtime_error(path + ": only float32 .npy is supported");
  const auto open = header.find('('), close = header.find(')');
  int dims[3] = {0, 0, 1}, nd = 0;
  std::string shape = header.substr(open + 1, close - open - 1);
  for (std::size_t pos = 0; pos < shape.size() && nd < 3;) {
    while (pos < shape.size() && !std::isdigit((unsigned char)shape[pos])) ++pos;
    if (pos >= shape.size()) break;
    dims[nd++] = std::stoi(shape.substr(pos));
    while (pos < shape.size() && std::isdigit((unsigned char)shape[pos])) ++pos;
  }
  if (nd < 2) throw std::runtime_error(path + ": expected shape (H, W) or (H, W, C)");
  Image image(dims[1], dims[0], nd == 3 ? dims[2] : 1);
  in.read(reinterpret_cast<char*>(image.pixels.data()),
          std::streamsize(image.pixels.size() * sizeof(float)));
  if (!in) throw std::runtime_error(path + ": truncated");
  // NumPy writes column-major arrays (e.g. transposed views) with 'fortran_order': True: element
  // (r, c, k) at r + H (c + W k). Reorder into rows with interleaved channels.
  if (header.find("'fortran_order': True") != std::string::npos) {
    const std::vector<float> f = image.pixels;
    const std::size_t H = image.height, W = image.width, C = image.channels;
    for (std::size_t k = 0; k < C; ++k)
      for (std::size_t c = 0; c < W; ++c)
        for (std::size_t r = 0; r < H; ++r)
          image.pixels[(r * W + c) * C + k] = f[r + H * (c + W * k)];
  }
  return image;
}

std::size_t first_non_finite(const Image& image) {
  const auto it = std::find_if(image.pixels.begin(), image.pixels.end(),
                               [](float v) { return !std::isfinite(v); });
  return std::size_t(it - image.pixels.begin());
}

double relative_l2(const Image& a, const Image& ref) {
  if (a.width != ref.width || a.height != ref.height || a.channels != ref.channels)
    throw std::invalid_argument("relative_l2: images differ in shape");
  double d2 = 0.0, r2 = 0.0;
  for (std::size_t i = 0; i < a.pixels.size(); ++i) {
    const double d = double(a.pixels[i]) - double(ref.pixels[i]);
    d2 += d * d;
    r2 += double(ref.pixels[i]) * ref.pixels[i];
  }
  return r2 > 0.0 ? std::sqrt(d2 / r2) : std::sqrt(d2);
}

namespace {

void write_rgb_png(const std::string& path, int w, int h, const std::vector<unsigned char>& rgb,
                   FileWrite how) {
  formats::AtomicFile file(path, how);
  {
    FILE* fp = std::fopen(file.temp_path().c_str(), "wb");
    if (!fp) throw std::runtime_error(path + ": cannot open for writing");
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
    png_infop info = png_create_info_struct(png);
    if (setjmp(png_jmpbuf(png))) {
      png_destroy_write_struct(&png, &info);
      std::fclose(fp);
      throw std::runtime_error(path + ": PNG encoding failed");
    }
    png_init_io(png, fp);
    png_set_IHDR(png, info, w, h, 8, PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE,
                 PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    // libpng's defaults (all five filters tried per row, zlib level 6) took 0.15-0.2 s for a
    // 1024² render, a fifth of a 4·10⁶-particle column command. The Sub filter with run-length
    // deflate takes ~20 ms there, and the file is ~20 % larger (457 against 376 KB).
    png_set_filter(png, PNG_FILTER_TYPE_BASE, PNG_FILTER_SUB);
    png_set_compression_strategy(png, Z_RLE);
    png_set_compression_level(png, 1);
    png_write_info(png, info);
    for (int row = 0; row < h; ++row)
      png_write_row(png, const_cast<unsigned char*>(rgb.data() + std::size_t(row) * w * 3));
    png_write_end(png, nullptr);
    png_destroy_write_struct(&png, &info);
    if (std::fclose(fp) != 0) throw std::runtime_error(path + ": write failed");
  }
  file.commit();
}

unsigned char to_byte(double v) {
  return (unsigned char)std::lround(std::clamp(v, 0.0, 1.0) * 255);
}

}  // namespace

std::array<double, 2> column_colour_range(const Image& image, double lo, double hi) {
  if (!(hi > 0.0) && !image.pixels.empty())
    hi = *std::max_element(image.pixels.begin(), image.pixels.end());
  if (!(hi > 0.0)) hi = 1.0;
  if (!(lo > 0.0) || lo >= hi) lo = hi * 1e-4;
  return {lo, hi};
}

std::vector<unsigned char> to_rgb8(const Image& image, double lo, double hi,
                                   const std::string& colours) {
  const int w = image.width, h = image.height;
  std::vector<unsigned char> rgb(std::size_t(w) * h * 3);
  if (image.channels == 1) {
    const std::array<double, 2> range = column_colour_range(image, lo, hi);
    lo = range[0], hi = range[1];
    const double llo = std::log10(lo), lhi = std::log10(hi);
    // The colours baked once (a colormap is piecewise linear between its anchors, so its table
    // reproduces it to rounding), not looked up by name per pixel.
    const std::vector<float> table =
        TransferFunction::from_spec(colours == "auto" ? "viridis" : colours).bake();
    tbb::parallel_for(0, h, [&](int row) {
      for (std::size_t p = std::size_t(row) * w; p < std::size_t(row + 1) * w; ++p) {
        const double v = image.pixels[p];
        const double t = v > 0 ? (std::log10(v) - llo) / (lhi - llo) : 0.0;
        const Rgba c = sample_baked(table, t);
        for (int k = 0; k < 3; ++k) rgb[p * 3 + k] = v > 0 ? to_byte(c[k]) : 0;
      }
    });
  } else {
    tbb::parallel_for(0, h, [&](int row) {
      for (std::size_t p = std::size_t(row) * w; p < std::size_t(row + 1) * w; ++p)
        for (int k = 0; k < 3; ++k) rgb[p * 3 + k] = to_byte(image.pixels[p * image.channels + k]);
    });
  }
  return rgb;
}

void write_png(const std::string& path, const Image& image, double lo, double hi,
               const std::string& colours, FileWrite how) {
  write_rgb_png(path, image.width, image.height, to_rgb8(image, lo, hi, colours), how);
}

}  // namespace sphstream::runtime
