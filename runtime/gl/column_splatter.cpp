// Column-mode splatting: the GL passes over the host preparation of column_splats.h.
#include "runtime/gl/column_splatter.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>

#include "runtime/core/column_lod_error.h"
#include "runtime/core/column_splats.h"
#include "runtime/core/stage_timer.h"
#include "runtime/gl/column_levels.h"
#include "runtime/gl/particle_window.h"

namespace sphstream::runtime::gl {

Image render_column(RenderContext& rc, const Frame& frame, RenderStats& stats,
                    std::size_t part_size) {
  const Camera& cam = frame.view.camera();
  if (frame.depth.empty || frame.in_view() == 0) return Image(cam.width, cam.height, 1);
  ColumnLevels levels(rc, frame);
  double upload = 0.0, splat = 0.0;
  std::uint64_t uploaded = 0;  // bytes
  // Draws one part's splats, bucket by bucket, through a window of their arrays.
  auto draw_part = [&](const ColumnSplats& splats) {
    const auto t0 = Clock::now();
    ParticleWindow window(
        {{0, 4, splats.pos_h.data()}, {1, 4, splats.box.data()}, {2, 1, splats.q.data()}},
        splats.size(), &rc.tally());
    for (std::size_t c = 0; c < splats.size(); c += window.capacity()) {
      const std::size_t e = std::min(splats.size(), c + window.capacity());
      const std::size_t offset = window.bind(c, e);
      levels.draw(splats.levels(), splats.bucket_begin, c, e, c, offset);
    }
    // The window's buffers are freed with it: the draws that read them must be queued first
    // (GL keeps a deleted buffer alive for the commands already issued).
    upload += window.upload_seconds();
    uploaded += window.uploaded_particles() * (4 + 4 + 1) * sizeof(float);
    splat += seconds_since(t0) - window.upload_seconds();
  };
  const ColumnPartTotals totals = prepare_column_parts(frame, part_size, stats, draw_part);
  stats.stage_seconds["upload"] = upload;
  stats.stage_seconds["splat"] = splat;
  Image image = levels.finish([&](int l) { return totals.used_from(l); }, stats);
  stats.extra["lod_error_estimate"] = column_lod_error_estimate(totals.lod_error2, frame, image);
  stats.extra["uploaded_bytes"] = uploaded;  // the splats' arrays, as resident_column.h reports
  return image;
}

}  // namespace sphstream::runtime::gl
