// The HUD panel (view_hud.h).
#include "apps/sphstream/view_hud.h"

#ifdef SPHSTREAM_HAVE_GLFW

#include <algorithm>
#include <cmath>

#if defined(__GNUC__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-function"
#pragma GCC diagnostic ignored "-Wsign-compare"
#pragma GCC diagnostic ignored "-Wmissing-field-initializers"
#endif
#include <stb/stb_easy_font.h>
#if defined(__GNUC__)
#pragma GCC diagnostic pop
#endif

namespace sphstream::app::view {

Shown hud_panel(const std::vector<std::string>& lines, int scale) {
  constexpr int kLine = 12, kMargin = 4;  // stb_easy_font's glyphs are ~7 pixels high
  int width = 0;
  for (const std::string& l : lines)
    width = std::max(width, stb_easy_font_width(const_cast<char*>(l.c_str())));
  Shown panel;
  panel.width = (width + 2 * kMargin) * scale;
  panel.height = (int(lines.size()) * kLine + 2 * kMargin) * scale;
  panel.rgb.assign(std::size_t(panel.width) * panel.height * 3, 40);  // dark grey
  // 4 vertices of 16 bytes (x, y, z floats, RGBA8) per quad; a line of 120 glyphs needs ~40 KB.
  std::vector<char> quads(1 << 17);
  for (std::size_t n = 0; n < lines.size(); ++n) {
    const int count = stb_easy_font_print(float(kMargin), float(kMargin + int(n) * kLine),
                                          const_cast<char*>(lines[n].c_str()), nullptr,
                                          quads.data(), int(quads.size()));
    for (int q = 0; q < count; ++q) {
      const float* v = reinterpret_cast<const float*>(quads.data() + q * 64);
      float x0 = v[0], y0 = v[1], x1 = v[0], y1 = v[1];
      for (int k = 1; k < 4; ++k) {
        x0 = std::min(x0, v[4 * k]), x1 = std::max(x1, v[4 * k]);
        y0 = std::min(y0, v[4 * k + 1]), y1 = std::max(y1, v[4 * k + 1]);
      }
      const int px0 = std::clamp(int(std::lround(x0 * scale)), 0, panel.width);
      const int px1 = std::clamp(int(std::lround(x1 * scale)), 0, panel.width);
      const int py0 = std::clamp(int(std::lround(y0 * scale)), 0, panel.height);
      const int py1 = std::clamp(int(std::lround(y1 * scale)), 0, panel.height);
      for (int y = py0; y < py1; ++y)
        std::fill_n(panel.rgb.begin() + (std::size_t(y) * panel.width + px0) * 3,
                    std::size_t(px1 - px0) * 3, 235);
    }
  }
  return panel;
}

}  // namespace sphstream::app::view

#endif
