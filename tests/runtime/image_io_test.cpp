// NumPy .npy images (runtime/core/image.h): a round trip, and arrays NumPy stores column-major
// ('fortran_order': True, as np.save writes a transposed or Fortran-ordered array) read in the
// right orientation instead of transposed.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>

#include "runtime/core/image.h"

namespace sphstream::runtime {
namespace {

std::string temp(const std::string& name) {
  return (std::filesystem::temp_directory_path() /
          ("sphstream_npy_" + std::to_string(::getpid()) + "_" + name))
      .string();
}

TEST(Npy, RoundTrip) {
  Image a(3, 2, 4);
  for (std::size_t i = 0; i < a.pixels.size(); ++i) a.pixels[i] = float(i) * 0.5f;
  const std::string p = temp("rt.npy");
  write_npy(p, a);
  const Image b = read_npy(p);
  EXPECT_EQ(b.width, 3);
  EXPECT_EQ(b.height, 2);
  EXPECT_EQ(b.channels, 4);
  EXPECT_EQ(b.pixels, a.pixels);
  std::filesystem::remove(p);
}

TEST(Npy, FortranOrderIsReadInItsOrientation) {
  // A 2×3 (H×W) array with value 10 r + c, stored column by column.
  const std::string header = "{'descr': '<f4', 'fortran_order': True, 'shape': (2, 3), }";
  std::string padded = header;
  while ((10 + padded.size() + 1) % 64) padded += ' ';
  padded += '\n';
  const std::string p = temp("f.npy");
  {
    std::ofstream out(p, std::ios::binary);
    out.write("\x93NUMPY\x01\x00", 8);
    const unsigned short len = static_cast<unsigned short>(padded.size());
    out.put(char(len & 0xff)).put(char(len >> 8));
    out << padded;
    for (int c = 0; c < 3; ++c)
      for (int r = 0; r < 2; ++r) {
        const float v = float(10 * r + c);
        out.write(reinterpret_cast<const char*>(&v), 4);
      }
  }
  const Image img = read_npy(p);
  ASSERT_EQ(img.width, 3);
  ASSERT_EQ(img.height, 2);
  for (int r = 0; r < 2; ++r)
    for (int c = 0; c < 3; ++c) EXPECT_EQ(img.at(c, r), float(10 * r + c)) << r << "," << c;
  std::filesystem::remove(p);
}

}  // namespace
}  // namespace sphstream::runtime
