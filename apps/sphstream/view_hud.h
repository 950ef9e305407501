// The view's heads-up display (key H): a few lines of text on an opaque panel in the window's
// top-left corner, drawn as its own small image over the frame (so a grab without the HUD is the
// frame itself, and with it differs only inside the panel). Glyphs come from stb_easy_font
// (libstb-dev), whose quads are axis-aligned rectangles, filled here into an RGB8 image.
#pragma once

#ifdef SPHSTREAM_HAVE_GLFW

#include <string>
#include <vector>

#include "apps/sphstream/view_display.h"

namespace sphstream::app::view {

// The panel holding `lines`, each glyph pixel `scale`² pixels: light text on dark grey.
Shown hud_panel(const std::vector<std::string>& lines, int scale = 2);

}  // namespace sphstream::app::view

#endif
