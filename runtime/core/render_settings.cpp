#include "runtime/core/render_settings.h"

#include <stdexcept>

namespace sphstream::runtime {

RenderMode parse_mode(const std::string& name) {
  if (name == "column") return RenderMode::Column;
  if (name == "dvr") return RenderMode::Dvr;
  if (name == "iso") return RenderMode::Iso;
  if (name == "mixed") return RenderMode::Mixed;
  throw std::invalid_argument("unknown mode '" + name + "' (expected column, dvr, iso or mixed)");
}

GridKind parse_grid(const std::string& name) {
  if (name == "full") return GridKind::Full;
  if (name == "adaptive") return GridKind::Adaptive;
  throw std::invalid_argument("unknown grid '" + name + "' (expected full or adaptive)");
}

const char* mode_name(RenderMode m) {
  switch (m) {
    case RenderMode::Column:
      return "column";
    case RenderMode::Dvr:
      return "dvr";
    case RenderMode::Iso:
      return "iso";
    case RenderMode::Mixed:
      return "mixed";
  }
  return "?";
}

}  // namespace sphstream::runtime
