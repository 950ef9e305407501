// The frame-time model and the particle budget it gives (frame_budget.h).
#include "runtime/stream/frame_budget.h"

#include <algorithm>
#include <cmath>

namespace sphstream::runtime {

FrameBudget::FrameBudget(double target_seconds, std::uint64_t ceiling, std::uint64_t floor,
                         double max_grid_scale)
    : target_(target_seconds),
      ceiling_(std::max(ceiling, floor)),
      floor_(floor),
      max_grid_scale_(std::max(1.0, max_grid_scale)) {}

void FrameBudget::observe(std::uint64_t particles, double seconds) {
  frames_.emplace_back(double(particles), seconds);
  last_ = particles;
  last_seconds_ = seconds;
  if (frames_.size() > kWindow) frames_.pop_front();
  fit();
}

// Weighted least squares of t = a + b·n, frame weights kForget^age, so that the model follows the
// view (the cost per particle changes with the particles' sizes on screen). With the frames' n
// all alike (or one frame) a says nothing: a line through the last fixed cost measured (through
// the origin before any was), t = a + b·n. a is kept >= 0 and b > 0: time does not fall with
// more particles.
void FrameBudget::fit() {
  double sw = 0, sn = 0, st = 0, snn = 0, snt = 0, w = 1.0;
  for (auto it = frames_.rbegin(); it != frames_.rend(); ++it, w *= kForget) {
    const auto [n, t] = *it;
    sw += w, sn += w * n, st += w * t, snn += w * n * n, snt += w * n * t;
  }
  const double var = snn - sn * sn / sw;
  b_ = frames_.size() >= 2 && var > 1e-6 * snn ? (snt - sn * st / sw) / var : -1.0;
  a_ = (st - b_ * sn) / sw;
  if (b_ > 0.0 && a_ >= 0.0) {
    fixed_known_ = true;
    known_fixed_ = a_;
    return;
  }
  a_ = fixed_known_ ? known_fixed_ : 0.0;
  b_ = snn > 0.0 ? (snt - a_ * sn) / snn : 0.0;
  if (!(b_ > 0.0)) {  // the frames are cheaper than that fixed cost: proportional
    a_ = 0.0;
    b_ = snn > 0.0 ? snt / snn : 0.0;
  }
}

double FrameBudget::predict(std::uint64_t particles) const {
  if (!(b_ > 0.0)) return target_;
  return a_ + b_ * double(particles);
}

std::uint64_t FrameBudget::next(bool resting) {
  // No frame measured yet: the first guess; none since the grid changed: the last frame's.
  std::uint64_t n = last_ > 0 ? last_ : kFirstGuess;
  if (b_ > 0.0) {
    const double want = (target_ - a_) / b_;
    n = want <= double(floor_) ? floor_ : want >= double(ceiling_) ? ceiling_ : std::uint64_t(want);
    if (last_ > 0) n = std::clamp(n, last_ / 2, last_ * 2);  // damped
  }
  if (resting && last_ > 0) n = std::max(n, last_ * 2);  // refine a still view
  n = std::clamp(n, floor_, ceiling_);
  if (max_grid_scale_ > 1.0) scale_grid(resting, n);
  asked_ = n;
  return n;
}

void FrameBudget::scale_grid(bool resting, std::uint64_t n) {
  double scale = grid_scale_;
  if (resting) {
    scale = std::max(1.0, scale / 2.0);
  } else if (!frames_.empty()) {
    const bool saturated = last_ > asked_ + asked_ / 10 || n <= floor_;  // no coarser cut
    const bool over = a_ > kFixedShare * target_ || (saturated && last_seconds_ > target_);
    const bool under = (fixed_known_ && a_ < kRefineShare * target_ && last_seconds_ <= target_ && !saturated) ||
                       (n >= ceiling_ && last_seconds_ < 0.5 * target_);
    if (over)
      scale = std::min(max_grid_scale_, scale * std::sqrt(2.0));
    else if (under)
      scale = std::max(1.0, scale / std::sqrt(2.0));
  }
  if (scale == grid_scale_) return;
  // Another grid, another cost: the frames are forgotten, and the fixed cost taken to scale as
  // the lattice's samples along each ray, 1/scale, until frames of distinct sizes measure it.
  known_fixed_ *= grid_scale_ / scale;
  a_ = known_fixed_;
  b_ = 0.0;
  grid_scale_ = scale;
  frames_.clear();
}

}  // namespace sphstream::runtime
