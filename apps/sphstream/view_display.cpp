#include "apps/sphstream/view_display.h"

#ifdef SPHSTREAM_HAVE_GLFW

namespace sphstream::app::view {

runtime::Image grab_window(int width, int height) {
  std::vector<unsigned char> rgb(std::size_t(width) * height * 3);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadBuffer(GL_BACK);
  glReadPixels(0, 0, width, height, GL_RGB, GL_UNSIGNED_BYTE, rgb.data());
  runtime::Image out(width, height, 3);
  for (int row = 0; row < height; ++row)
    for (int col = 0; col < width; ++col)
      for (int k = 0; k < 3; ++k)
        out.at(col, row, k) = rgb[(std::size_t(height - 1 - row) * width + col) * 3 + k];
  return out;
}
}  // namespace sphstream::app::view

#endif
