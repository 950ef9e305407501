// FrameBudget: a frame-time target turned into each frame's particle budget (`fly --target-ms`).
// A LOD store's frame costs about a + b·n for the n particles of its cut (the view transform,
// the resampling or splatting, and the pager's work all scale with n; a is the per-frame fixed
// cost: grid set-up, ray casting of the pixels, the image); the model is fitted by least squares
// over the last kWindow frames as they are rendered (recent frames weigh more), and the next frame
// gets the n whose predicted time is the target. The cut is then fitted to n by FrameSource
// (fit_lod_quality: the smallest λ whose cut fits), so the target chooses the level of detail.
// Steps are damped (at most ×2 or ÷2 of the last frame's particles), so one outlier frame (a cache
// miss) does not swing the next. Until a frame is measured a frame gets kFirstGuess particles (a
// quick first frame: ~0.05 s on llvmpipe, a few ms on a GPU); the caller leaves the first frame out
// of the model (shader compilation, first-touch of buffers, the thread pool's start). While the
// camera rests, each frame doubles the budget past the model's, up to the cut at the quality asked:
// a still view refines to the exact frame. What it cannot do: coarsen a cut below what the tree
// allows (a camera inside a node's cell always refines it, fit_lod_quality), or model a cost
// that is not linear in the particles (column splats grow with their pixel footprint): the
// window then re-fits as the view changes.
#pragma once

#include <cstdint>
#include <deque>

namespace sphstream::runtime {

class FrameBudget {
 public:
  static constexpr int kWindow = 8;
  static constexpr double kForget = 0.6;  // a frame's weight in the fit per frame of age
  static constexpr std::uint64_t kFirstGuess = 100000;
  // ceiling: the most particles a frame may have (the memory budget's); floor: the fewest.
  FrameBudget(double target_seconds, std::uint64_t ceiling, std::uint64_t floor = 1000);

  // The particle budget of the next frame; `resting`: its view is the previous frame's.
  std::uint64_t next(bool resting);
  // The model's time for n particles (the target before two frames are measured).
  double predict(std::uint64_t particles) const;
  // A rendered frame: its particles and its time.
  void observe(std::uint64_t particles, double seconds);

  double target() const { return target_; }
  double fixed_seconds() const { return a_; }         // a
  double seconds_per_particle() const { return b_; }  // b

 private:
  void fit();
  double target_;
  std::uint64_t ceiling_, floor_;
  std::uint64_t last_ = 0;                        // the particles of the last frame observed
  std::deque<std::pair<double, double>> frames_;  // (particles, seconds)
  double a_ = 0.0, b_ = 0.0;
};

}  // namespace sphstream::runtime
