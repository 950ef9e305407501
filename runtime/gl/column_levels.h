// ColumnLevels: the GL column mode's images of the 2D level of detail (column_splats.h) and the
// passes over them that both column paths share: the host-prepared one (column_splatter.h) and
// the one over resident parts (resident_column.h). Splats are drawn bucket by bucket from the
// SSBOs bound at 0 (pos_h), 1 (box) and 2 (q), then the levels are summed into level 0 and read
// back.
#pragma once

#include <cstddef>
#include <vector>

#include "runtime/core/image.h"
#include "runtime/core/renderer.h"
#include "runtime/gl/render_context.h"

namespace sphstream::runtime::gl {

class ColumnLevels {
 public:
  ColumnLevels(RenderContext& rc, const Frame& frame);
  int levels() const { return int(tex_.size()); }
  // Draws splats [a, b) of the bound arrays, which hold splat `first` at index `offset`, bucket
  // by bucket: bucket k (2·level + clipped) holds [bucket_begin[k], bucket_begin[k + 1]) of
  // `levels` levels. Makes the levels not made yet.
  void draw(int levels, const std::vector<std::size_t>& bucket_begin, std::size_t a, std::size_t b,
            std::size_t first, std::size_t offset);
  // Sums the levels from which `used_from(l)` says something was drawn into level 0 and reads it
  // back: the column image (negative float rounding set to 0).
  template <class UsedFrom>
  Image finish(const UsedFrom& used_from, RenderStats& stats) {
    std::vector<bool> from(tex_.size());
    for (int l = 0; l < levels(); ++l) from[l] = used_from(l);
    return finish(from, stats);
  }

 private:
  void add_level();
  Image finish(const std::vector<bool>& used_from, RenderStats& stats);

  RenderContext& rc_;
  const Frame& frame_;
  const Program* programs_[2];  // unclipped, clipped
  std::vector<Texture> tex_;
  std::vector<Framebuffer> fbo_;
  std::vector<int> w_, h_;
};

}  // namespace sphstream::runtime::gl
