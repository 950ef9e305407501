#version 450
// Resampling of one slab: invocation (p, s) adds particle p's kernel to every vertex of held
// slice s that lies inside its support, evaluated at the TRUE view-space vertex position
// z_k (u_i, v_j, 1) (perspective_grid.h):
//   num[v] += q_p W(|x_v − x_p|, h_p),  den[v] += w_p W(...)
// (den: DENOMINATOR only — when normalising or for the coverage, raymarch_slab.comp)
// with h_p already widened on the host. Additions are atomic float adds
// (GL_NV_shader_atomic_float) or, without it, a compare-and-swap loop on the float's bits.
// Layout of num/den: [s][j][i], i fastest.
// Level of detail: the lattice is every u_step-th column, row and slice of the grid (u_step = 2^L;
// 1 = the slab itself), u_dims its columns and rows, stored from index u_base on; lattice vertex
// (i, j, s) is grid vertex
// (i·u_step, j·u_step, u_k0 + s·u_step_z), at its true position (columns beyond the image included).
// LARGE = 0: one invocation per (particle, slice), for supports a few cells wide.
// LARGE = 1: one work group per (particle, slice), its 64 invocations striding over the vertices
//            of the disc's box, so a particle spanning thousands of vertices keeps every SIMD
//            lane busy instead of serialising its loop on one.
#if ATOMIC_FLOAT
#extension GL_NV_shader_atomic_float : require
#endif
layout(local_size_x = 64) in;

#include "common/kernel.glsl"
#include "common/grid.glsl"

layout(std430, binding = 0) readonly buffer Positions { vec4 pos_h[]; };  // view xyz, h_eff
layout(std430, binding = 1) readonly buffer Weights { vec2 weight[]; };   // q, w
#if ATOMIC_FLOAT
layout(std430, binding = 2) buffer Numerator { float num[]; };
layout(std430, binding = 3) buffer Denominator { float den[]; };
#define ADD(buf, idx, value) atomicAdd(buf[idx], value)
#else
layout(std430, binding = 2) buffer Numerator { uint num[]; };
layout(std430, binding = 3) buffer Denominator { uint den[]; };
#define ADD(buf, idx, value) atomic_add_bits(buf, idx, value)
#endif

uniform int u_first;  // first candidate in the resident particle window
uniform int u_count;  // candidates
uniform int u_k0;     // grid slice of held slice 0
uniform int u_step;   // lattice step in grid indices (2^L)
uniform int u_step_z; // lattice step in slices (u_step, or finer on the adaptive grid)
uniform ivec2 u_dims; // lattice columns, rows
uniform int u_base;   // index of lattice vertex 0 in num/den (the adaptive grid's level offset)

#ifdef CULL_LEVEL
// The adaptive grid (brick_renderer.cpp) reads a level's lattice only inside the bricks of that
// level, so a particle whose disc on this slice meets none of them (the slab's other levels,
// retired or empty tiles) adds nothing that is read and returns at once.
layout(std430, binding = 9) readonly buffer BrickLevels { int brick_level[]; };
uniform ivec2 u_tiles;
uniform int u_level;

bool meets_level(int ilo, int ihi, int jlo, int jhi) {
  // Tiles containing the box's vertices: a vertex on a tile boundary belongs to both sides.
  const int x0 = max(ilo * u_step - 1, 0) / 16, x1 = min(ihi * u_step / 16, u_tiles.x - 1);
  const int y0 = max(jlo * u_step - 1, 0) / 16, y1 = min(jhi * u_step / 16, u_tiles.y - 1);
  for (int ty = y0; ty <= y1; ++ty)
    for (int tx = x0; tx <= x1; ++tx)
      if (brick_level[ty * u_tiles.x + tx] == u_level) return true;
  return false;
}
#endif

#if !ATOMIC_FLOAT
// GLSL cannot pass buffer arrays to functions, so the CAS loop is a macro per buffer.
#define atomic_add_bits(buf, idx, value)                                             \
  {                                                                                  \
    uint old_ = buf[idx];                                                            \
    for (;;) {                                                                       \
      const uint seen_ = old_;                                                       \
      old_ = atomicCompSwap(buf[idx], seen_, floatBitsToUint(uintBitsToFloat(seen_) + (value))); \
      if (old_ == seen_) break;                                                      \
    }                                                                                \
  }
#endif

void main() {
#if LARGE
  const int p = int(gl_WorkGroupID.x);
  const int s = int(gl_WorkGroupID.y);
  const int lane = int(gl_LocalInvocationID.x);
#else
  const int p = int(gl_GlobalInvocationID.x);
  const int s = int(gl_GlobalInvocationID.y);
#endif
  if (p >= u_count) return;
  const vec4 ph = pos_h[u_first + p];
  const float h = ph.w, rho = 2.0 * h;
  const float zk = slice_depth[u_k0 + s * u_step_z].x;
  const float dz = zk - ph.z;
  if (abs(dz) >= rho) return;
  // The support meets plane z = zk in a disc of radius rk around (x, y): vertex index ranges.
  const float rk = sqrt(rho * rho - dz * dz);
  const float cols = float(u_grid.x), rows = float(u_grid.y);
  // Grid indices of the disc's box, then lattice indices (division by a power of two: exact).
  const float step = float(u_step), lcols = float(u_dims.x), lrows = float(u_dims.y);
  const float ia = (((ph.x - rk) / zk / u_tan.x + 1.0) * 0.5 * cols - 0.5) / step;
  const float ib = (((ph.x + rk) / zk / u_tan.x + 1.0) * 0.5 * cols - 0.5) / step;
  const float ja = ((1.0 - (ph.y + rk) / zk / u_tan.y) * 0.5 * rows - 0.5) / step;
  const float jb = ((1.0 - (ph.y - rk) / zk / u_tan.y) * 0.5 * rows - 0.5) / step;
  const int i0 = int(ceil(clamp(ia, -1.0, lcols))), i1 = int(floor(clamp(ib, -1.0, lcols)));
  const int j0 = int(ceil(clamp(ja, -1.0, lrows))), j1 = int(floor(clamp(jb, -1.0, lrows)));
  const int ilo = max(i0, 0), ihi = min(i1, u_dims.x - 1);
  const int jlo = max(j0, 0), jhi = min(j1, u_dims.y - 1);
#ifdef CULL_LEVEL
  if (!meets_level(ilo, ihi, jlo, jhi)) return;
#endif
  const vec2 qw = weight[u_first + p];
  const float inv_h3 = 1.0 / (h * h * h);
  // Vertex (i, j) of the lattice lies at view (x0 + i·ax, y0 + j·ay) on this slice: offsets
  // from the particle are affine in the indices, so the loops need no division (grid_u and
  // grid_v divide per call, which llvmpipe does not hoist).
  const float ax = 2.0 * step / cols * u_tan.x * zk, ay = -2.0 * step / rows * u_tan.y * zk;
  const float x0 = grid_u(0.0) * zk - ph.x, y0 = grid_v(0.0) * zk - ph.y;
  const float rho2 = rho * rho, inv_h = 1.0 / h;
#if LARGE
  // The 64 invocations as an 8×8 tile striding over the box (no integer division per vertex:
  // it is scalarised on CPU drivers).
  const int lx = lane & 7, ly = lane >> 3;
  for (int j = jlo + ly; j <= jhi; j += 8) {
    const float dy = y0 + float(j) * ay;
    const float ryz2 = dy * dy + dz * dz;
    const int row = u_base + (s * u_dims.y + j) * u_dims.x;
    for (int i = ilo + lx; i <= ihi; i += 8) {
      const float dx = x0 + float(i) * ax;
      const float r2 = dx * dx + ryz2;
      if (r2 >= rho2) continue;
      const float wk = kernel_w(sqrt(r2) * inv_h) * inv_h3;
      ADD(num, row + i, qw.x * wk);
#if DENOMINATOR
      ADD(den, row + i, qw.y * wk);
#endif
    }
  }
#else
  for (int j = jlo; j <= jhi; ++j) {
    const float dy = y0 + float(j) * ay;
    const float ryz2 = dy * dy + dz * dz;
    const int row = u_base + (s * u_dims.y + j) * u_dims.x;
    for (int i = ilo; i <= ihi; ++i) {
      const float dx = x0 + float(i) * ax;
      const float r2 = dx * dx + ryz2;
      if (r2 >= rho2) continue;
      const float wk = kernel_w(sqrt(r2) * inv_h) * inv_h3;
      ADD(num, row + i, qw.x * wk);
#if DENOMINATOR
      ADD(den, row + i, qw.y * wk);
#endif
    }
  }
#endif
}
