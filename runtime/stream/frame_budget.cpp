// The frame-time model and the particle budget it gives (frame_budget.h).
#include "runtime/stream/frame_budget.h"

#include <algorithm>
#include <cmath>

namespace sphstream::runtime {

FrameBudget::FrameBudget(double target_seconds, std::uint64_t ceiling, std::uint64_t floor)
    : target_(target_seconds), ceiling_(std::max(ceiling, floor)), floor_(floor) {}

void FrameBudget::observe(std::uint64_t particles, double seconds) {
  frames_.emplace_back(double(particles), seconds);
  last_ = particles;
  if (frames_.size() > kWindow) frames_.pop_front();
  fit();
}

// Weighted least squares of t = a + b·n, frame weights kForget^age, so that the model follows the
// view (the cost per particle changes with the particles' sizes on screen); with the frames' n
// all alike (or one frame), a line through the origin, t = b·n. a is kept >= 0 and b > 0: time
// does not fall with more particles.
void FrameBudget::fit() {
  double sw = 0, sn = 0, st = 0, snn = 0, snt = 0, w = 1.0;
  for (auto it = frames_.rbegin(); it != frames_.rend(); ++it, w *= kForget) {
    const auto [n, t] = *it;
    sw += w, sn += w * n, st += w * t, snn += w * n * n, snt += w * n * t;
  }
  const double var = snn - sn * sn / sw;
  b_ = frames_.size() >= 2 && var > 1e-6 * snn ? (snt - sn * st / sw) / var : -1.0;
  a_ = (st - b_ * sn) / sw;
  if (!(b_ > 0.0) || a_ < 0.0) {  // degenerate or unphysical: proportional through the origin
    a_ = 0.0;
    b_ = snn > 0.0 ? snt / snn : 0.0;
  }
}

double FrameBudget::predict(std::uint64_t particles) const {
  if (!(b_ > 0.0)) return target_;
  return a_ + b_ * double(particles);
}

std::uint64_t FrameBudget::next(bool resting) {
  std::uint64_t n = kFirstGuess;  // no frame measured yet
  if (b_ > 0.0) {
    const double want = (target_ - a_) / b_;
    n = want <= double(floor_) ? floor_ : want >= double(ceiling_) ? ceiling_ : std::uint64_t(want);
    if (last_ > 0) n = std::clamp(n, last_ / 2, last_ * 2);  // damped
  }
  if (resting && last_ > 0) n = std::max(n, last_ * 2);  // refine a still view
  return std::clamp(n, floor_, ceiling_);
}

}  // namespace sphstream::runtime
