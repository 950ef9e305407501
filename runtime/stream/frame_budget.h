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
// a still view refines to the exact frame.
// The grid (volume modes on the adaptive grid, max_grid_scale > 1): a frame's lattice cells are
// grid_scale() times the user's --grid-cell. Ray casting the lattice costs about the same however
// few particles fill it, so a target below that fixed cost cannot be met by λ alone: the scale
// grows by √2 while the fixed cost takes more than kFixedShare of the target, or the frames miss
// it with a cut that coarsens no further (more particles than asked, or the floor); it shrinks
// by √2 when the fixed cost falls under kRefineShare of it (and the frames meet it), or the cut
// at the quality asked fits
// in half the time. Each change restarts the model (another grid, another cost); a resting camera
// halves the scale each frame down to 1, so the still view still ends at the exact frame.
// What it cannot do: coarsen a cut below what the tree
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
  static constexpr double kFixedShare = 0.5, kRefineShare = 0.15;
  // ceiling: the most particles a frame may have (the memory budget's); floor: the fewest;
  // max_grid_scale: how much coarser than the user's the grid may get (1: the grid is fixed).
  FrameBudget(double target_seconds, std::uint64_t ceiling, std::uint64_t floor = 1000,
              double max_grid_scale = 1.0);

  // The particle budget of the next frame; `resting`: its view is the previous frame's.
  std::uint64_t next(bool resting);
  // The model's time for n particles (the target before two frames are measured).
  double predict(std::uint64_t particles) const;
  // A rendered frame: its particles and its time.
  void observe(std::uint64_t particles, double seconds);

  // The grid cell's multiple of the user's for the frame next() was asked for.
  double grid_scale() const { return grid_scale_; }
  double target() const { return target_; }
  double fixed_seconds() const { return a_; }         // a
  double seconds_per_particle() const { return b_; }  // b

 private:
  void fit();
  void scale_grid(bool resting, std::uint64_t n);
  double target_;
  std::uint64_t ceiling_, floor_;
  double max_grid_scale_, grid_scale_ = 1.0;
  std::uint64_t asked_ = 0;                       // the budget next() gave last
  std::uint64_t last_ = 0;                        // the particles of the last frame observed
  double last_seconds_ = 0.0;                     // and its time
  std::deque<std::pair<double, double>> frames_;  // (particles, seconds)
  double a_ = 0.0, b_ = 0.0;
  bool fixed_known_ = false;  // a was measured (frames of distinct sizes), as known_fixed_
  double known_fixed_ = 0.0;
};

}  // namespace sphstream::runtime
