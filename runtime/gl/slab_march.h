// The slab loop of the volume modes on the full grid (slab_renderer.h says what it does), shared
// by the frames whose particles the host prepares (slab_renderer.cpp) and those over parts
// resident on the GPU (resident_slabs.h). They differ only in where a slab's candidates come
// from: SlabClass below, one per (level of detail, size) class of the frame's particles.
#pragma once

#include <cstddef>
#include <memory>
#include <utility>
#include <vector>

#include "runtime/core/image.h"
#include "runtime/core/periodic.h"
#include "runtime/core/perspective_grid.h"
#include "runtime/core/render_settings.h"
#include "runtime/core/renderer.h"
#include "runtime/gl/gl_objects.h"
#include "runtime/gl/render_context.h"

namespace sphstream::runtime::gl {

// Supports wider than this many cells (radius, at their nearest depth, in cells of their level)
// take the work-group-per-(particle, slice) shader variant (resample_scatter.comp, LARGE).
inline constexpr double kSlabLargeRadiusCells = 4.0;
// Coarsest level of detail: lattice step 2^kMaxSlabLevel.
inline constexpr int kMaxSlabLevel = 8;
// Classes of particles: 2·level + large.
inline constexpr int kSlabClasses = 2 * (kMaxSlabLevel + 1);

// Level of detail of a particle: the smallest L with its support radius, in lateral cells at the
// far side of its support (where it spans the fewest cells), at most max_cells · 2^L; 0 when
// max_cells <= 0. Every level-L particle thus spans more than max_cells/2 lattice cells per
// support radius everywhere, which bounds the trilinear interpolation error (tests/gl/lod_test).
int slab_level_of(double z, double h, const PerspectiveGrid& grid, double max_cells);
bool is_large_support(double z, double h, const PerspectiveGrid& grid, int level);

// The slice depths as the shaders read them (grid.glsl's slice_depth: z_k, z_{k+1} − z_k), and
// 2^kMaxSlabLevel beyond the last slice for the coarse lattices' extra layer.
std::vector<float> slice_depth_table(const PerspectiveGrid& grid);

// The particles of one class on the GPU, ordered so that those a slab needs are one range. The
// adaptive grid's classes (brick_march.h) are slabs' too: theirs are keyed by slab, not slice.
class SlabClass {
 public:
  SlabClass(int level, bool large, bool lod = false) : level_(level), large_(large), lod_(lod) {}
  virtual ~SlabClass() = default;
  int level() const { return level_; }  // lattice step 2^level
  bool large() const { return large_; }
  // Adaptive grid: scattered into the level's LOD lattice, interpolated into finer bricks.
  bool lod() const { return lod_; }
  virtual std::size_t size() const = 0;
  // [lo, hi): every particle whose support overlaps the depths of slices (ka, kb) lies in it;
  // on the adaptive grid, every particle reaching slab ka (= kb).
  virtual std::pair<std::size_t, std::size_t> candidates(int ka, int kb) const = 0;
  // The most particles one bind() takes.
  virtual std::size_t capacity() const = 0;
  // Binds particles [a, b) (b − a <= capacity()) as resample_scatter.comp's pos_h (binding 0:
  // view x, y, z, h_eff) and weights (binding 1: q, w); returns the index of a there.
  virtual std::size_t bind(std::size_t a, std::size_t b) = 0;
  virtual double upload_seconds() const { return 0.0; }
  // Particles uploaded host to GPU for it (24 B each: pos_h and weights).
  virtual std::size_t uploaded_particles() const { return 0; }

 private:
  int level_;
  bool large_, lod_;
};

// GPU side of the resampling: slice depths, the num/den slab buffers and the coarse level
// lattices, over the classes' particles.
class SlabResampler {
 public:
  // `weights`: the particles carry w (ViewParticles::w); the denominator is summed when
  // normalising or for the coverage.
  SlabResampler(RenderContext& rc, const RenderSettings& s, bool weights, const ClipBox& clip,
                const PerspectiveGrid& grid, std::vector<SlabClass*> classes, int max_held);
  ~SlabResampler();

  bool normalize() const { return normalize_; }
  bool denominator() const { return denominator_; }
  GLuint num() const { return num_.id(); }
  GLuint den() const { return den_.id(); }
  double upload_seconds() const;
  std::uint64_t uploaded_bytes() const;  // the classes' uploads, host to GPU

  // Zeroes num/den and resamples held slices [k0, k0 + held), the coarse levels included (then
  // interpolated into num/den); returns the candidate count.
  std::uint64_t resample(int k0, int held);
  void bind_grid_uniforms(const Program& prog) const;

 private:
  struct Class {
    SlabClass* particles = nullptr;
    const Program* program = nullptr;
  };
  void clear(GLuint num, GLuint den, std::size_t floats) const;

  const PerspectiveGrid& grid_;
  bool normalize_, denominator_;
  ClipBox clip_;
  std::vector<Class> classes_;
  int levels_ = 0;  // coarsest level with particles
  Buffer depths_, num_, den_;
  std::vector<Buffer> lod_num_, lod_den_;  // level L at [L − 1]
  const Program* upsample_ = nullptr;
  std::size_t slice_floats_ = 0;
};

// The rays' state from slab to slab and the ray cast of each (raymarch_slab.comp).
class SlabCaster {
 public:
  // `s` resolved; coverage: the coverage is summed (with the resampler's denominator).
  SlabCaster(RenderContext& rc, const RenderSettings& s, const PerspectiveGrid& grid,
             bool normalize, bool coverage);
  // Composites slices [k0, k1) of the resampler's slab; returns the rays still active.
  GLuint cast(const SlabResampler& resampler, int k0, int k1);
  void read(Image& image) const;

 private:
  const PerspectiveGrid& grid_;
  const RenderSettings& s_;
  Buffer ray_state_, ray_last_, ray_coverage_, counter_;
  Texture tf_;
  const Program* program_ = nullptr;
  std::vector<float> iso_;
};

// The slab loop's figures: seconds resampling and ray casting, and the stats' slab counts.
struct SlabMarch {
  const PerspectiveGrid& grid;
  int slab_slices = 1, halo = 0;  // halo: the gradients' slice behind a slab (iso, mixed)
  double resample_seconds = 0.0, raycast_seconds = 0.0;
  int slabs() const { return grid.slab_count(slab_slices); }
  // Resamples and ray-casts slab `slab`, counting it into stats (particles_resampled,
  // slabs_processed, slabs_skipped when no ray is left); returns whether any ray is active.
  bool march(SlabResampler& resampler, SlabCaster& caster, int slab, RenderStats& stats);
};

// The slabs of `grid` for resolved settings s: the halo slice for iso/mixed gradients, slices
// per slab as slab_slices_for makes them; the grid's and the slabs' figures go into stats.
SlabMarch plan_slabs(const RenderContext& rc, const PerspectiveGrid& grid, const RenderSettings& s,
                     RenderStats& stats);

// Slices per slab such that num/den ([held][rows][columns] floats) fit one SSBO block.
int slab_slices_for(const RenderContext& rc, const PerspectiveGrid& grid, int wanted, int halo);

}  // namespace sphstream::runtime::gl
