#version 450
// The volume modes over resident parts (runtime/gl/resident_slabs.cpp): in float on the GPU,
// what the host does with a frame's ViewParticles before its slabs are resampled. One dispatch
// covers the ranges of parts an arena block holds (resident_parts.h). PASS selects:
//   0  the frame's figures (runtime/core/depth_fit.h, renderer.cpp's resolve_settings): the depth
//      range's near, far and nearest support front, the particles in view, the range of their
//      densities, and the angular extent of those wholly in front of the eye
//      (opacity_length.cpp's first pass);
//   1  the smallest smoothing length of the supports reaching in front of u_zc (depth_fit.h's
//      uniform slices);
//   2  opacity_length.cpp's second pass: α V per angular bin;
//   3  the candidates of slices [u_k_lo, u_k_hi] per (class, bucket): class 2·level + large as
//      slab_renderer.cpp's prepare_particles makes them, bucket the number of slice depths at or
//      in front of the support's front; the count, and the farthest support back of each;
//   4  the candidates written to their places (cursors from the host's prefix of pass 3): view
//      position and widened h, q and w, as slab_march.h's classes hold them;
// and on the adaptive grid (runtime/gl/resident_bricks.cpp), BrickGrid's construction from the
// particles (runtime/core/brick_grid.cpp), in float:
//   5  every particle's reach (tiles, slabs, particle level P): the smallest widened h of the
//      supports reaching each brick;
//   6  with the bricks' levels from those: the particle's entries, one per class it joins
//      ((lod·5 + level)·2 + large, brick_march.h) in the bucket of its first slab; the count and
//      the last slab reached of each, and how many particles are interpolated somewhere;
//   7  the entries written to their places (cursors from the host's prefix of pass 6).
#if PASS == 2 && ATOMIC_FLOAT
#extension GL_NV_shader_atomic_float : require
#endif
layout(local_size_x = 64) in;

#include "common/grid.glsl"
#if PASS == 2
#include "common/transfer.glsl"
#endif

layout(std430, binding = 0) readonly buffer Positions { vec4 part_pos_h[]; };  // − origin, h
layout(std430, binding = 1) readonly buffer MassDensity { vec2 part_mass_density[]; };
struct Range {
  uint first, count, group_begin, pad;
  vec4 offset;
};
layout(std430, binding = 3) readonly buffer Ranges { Range ranges[]; };
#if PASS == 0
// Floats as order-preserving keys (okey) where they may be negative, as bits where not.
layout(std430, binding = 2) buffer Figures {
  uint near_bits, far_bits, front_key, kept, value_lo_key, value_hi_key;
  uint u0_key, u1_key, v0_key, v1_key, front_kept;
};
#elif PASS == 1
layout(std430, binding = 2) buffer MinH { uint h_bits; };
#elif PASS == 2
#if ATOMIC_FLOAT
layout(std430, binding = 2) buffer Bins { float bins[]; };
#else
layout(std430, binding = 2) buffer Bins { uint bins[]; };
#endif
#elif PASS == 3 || PASS == 6
layout(std430, binding = 2) buffer Counts { uint bucket_count[]; };
layout(std430, binding = 5) buffer Backs { uint bucket_back_bits[]; };  // 6: the last slab
#elif PASS == 5
layout(std430, binding = 2) buffer BrickHMin { uint brick_h_bits[]; };
#else
layout(std430, binding = 2) buffer Cursors { uint bucket_cursor[]; };
layout(std430, binding = 6) writeonly buffer OutPositions { vec4 out_pos_h[]; };
layout(std430, binding = 7) writeonly buffer OutWeights { vec2 out_weight[]; };
#endif
#if PASS >= 6
layout(std430, binding = 8) readonly buffer BrickLevels { int brick_level[]; };
#endif
#if PASS == 6
layout(std430, binding = 9) buffer Interpolated { uint interpolated_count; };
#endif

uniform uint u_range_begin, u_range_count;  // this dispatch's ranges of the table
uniform mat3 u_rot;        // world → view rotation (columns: the view axes' world components)
uniform vec4 u_frustum;    // tan_x, tan_y, 1/√(1 + tan_x²), 1/√(1 + tan_y²)
uniform int u_density;     // 1: the parts carry their densities
uniform float u_min_h_cells;
uniform float u_kappa;       // pass 0: the view's pixel angle (depth_fit); 3-7: the grid's κ
uniform float u_near_ratio;  // pass 0
uniform float u_zc;          // pass 1
uniform vec4 u_extent;       // pass 2: u0, u1, v0, v1
uniform vec2 u_bin_size;     // pass 2: du, dv
uniform int u_bins;          // pass 2: per axis
uniform float u_f0;          // pass 2: the kernel's column through its centre, f(0)
uniform int u_k_lo, u_k_hi;  // passes 3, 4: the slices whose candidates are placed
uniform int u_depths;        // passes 3, 4: slice depths held (slices + 2^kMaxLevel)
uniform float u_max_cells;   // passes 3, 4: resample_max_radius_cells (<= 0: no LOD)
uniform int u_weights;       // passes 4, 7: 1: w = m/ρ is summed (else 0)

const int kMaxLevel = 8;             // slab_march.h
const float kSlabLargeRadiusCells = 4.0;  // slab_march.h

shared float s_lo[5 * 64];  // near, front, value, u, v: minima
shared float s_hi[4 * 64];  // far, value, u, v: maxima
shared uint s_n[2 * 64];    // kept, kept wholly in front

uint okey(float f) {
  const uint b = floatBitsToUint(f);
  return (b & 0x80000000u) != 0u ? ~b : b | 0x80000000u;
}

float widened_h(float h, float z) {
  const float floor_h = u_min_h_cells * u_kappa * z;
  return h > floor_h ? h : floor_h;
}

bool meets_frustum(vec3 v, float r) {
  const float tx = u_frustum.x, ty = u_frustum.y, nx = u_frustum.z, ny = u_frustum.w;
  return !(v.z + r <= 0.0) && !((v.x - tx * v.z) * nx > r) && !((-v.x - tx * v.z) * nx > r) &&
         !((v.y - ty * v.z) * ny > r) && !((-v.y - ty * v.z) * ny > r);
}

// The support wholly outside the periodic box (grid.glsl's u_box uniforms).
bool outside_box(vec3 v, float r) {
  const vec3 c = transpose(u_box_axes) * (v - u_box_origin);
  return any(lessThanEqual(c + r, vec3(0.0))) || any(greaterThanEqual(c - r, vec3(u_box_size)));
}

#if PASS == 2 && !ATOMIC_FLOAT
#define ADD_BIN(idx, value)                                                                 \
  {                                                                                         \
    uint old_ = bins[idx];                                                                  \
    for (;;) {                                                                              \
      const uint seen_ = old_;                                                              \
      old_ = atomicCompSwap(bins[idx], seen_, floatBitsToUint(uintBitsToFloat(seen_) + (value))); \
      if (old_ == seen_) break;                                                             \
    }                                                                                       \
  }
#elif PASS == 2
#define ADD_BIN(idx, value) atomicAdd(bins[idx], value)
#endif

#if PASS >= 5
// The adaptive grid (BrickGrid's layout and PerspectiveGrid's slices).
uniform ivec2 u_tiles;
uniform int u_slabs, u_slab_slices, u_max_level;
uniform vec2 u_brick_tan;    // tan_x = u(columns − ½), tan_y = v(−½)
uniform vec2 u_size;         // columns, rows
uniform float u_padded_k;    // slabs · slab slices
uniform float u_z_near, u_z_uniform, u_delta, u_k_uniform, u_log_ratio, u_last_depth;
uniform float u_lod_cells;   // BrickGridOptions::particle_lod_cells (<= 0: none)
const float kBrickLargeRadiusCells = 16.0;  // brick_march.h
const int kBrickLevels = 5;
const int kTile = 16;

float slice_of_depth(float z) {
  if (z <= u_z_uniform && u_delta > 0.0) return (z - u_z_near) / u_delta;
  return u_k_uniform + log(z / u_z_uniform) / u_log_ratio;
}

// brick_grid.h's disc_slope_range.
bool disc_slope_range(float a, float z, float r, out float lo, out float hi) {
  const float den = z * z - r * r;
  lo = 0.0;
  hi = 0.0;
  if (!(z > r) || !(den > 0.0)) return false;
  const float disc = sqrt(max(0.0, a * a + den));
  lo = (a * z - r * disc) / den;
  hi = (a * z + r * disc) / den;
  return true;
}

// brick_grid.cpp's tile_range: t0 > t1 when none.
ivec2 tile_range(float a, float b, int tiles) {
  const float k = float(kTile);
  ivec2 t = ivec2(int(clamp(floor((a - 1.0) / k), 0.0, float(tiles - 1))),
                  int(clamp(floor((b + 1.0) / k), 0.0, float(tiles - 1))));
  if (b + 1.0 < 0.0 || a - 1.0 > k * float(tiles)) t.y = t.x - 1;
  return t;
}

// BrickGrid's Reach of a support of widened h: tiles (x0, x1, y0, y1) and slabs (lo, hi), all
// inclusive, and the particle level; false when it reaches no brick.
bool reach_of(vec3 v, float h, out ivec4 tiles, out ivec2 slabs, out int level) {
  const float rad = 2.0 * h, z = v.z;
  tiles = ivec4(0, -1, 0, -1);
  slabs = ivec2(0, -1);
  level = 0;
  if (!(z + rad > 0.0)) return false;
  if (u_lod_cells > 0.0) {
    const float far = max(min(z + rad, u_last_depth), u_z_near);
    const float cells = rad / (u_kappa * far);
    while (level < u_max_level && cells > u_lod_cells * float(1 << level)) ++level;
  }
  // One index of slack, plus one level-P cell for an interpolated particle.
  const float slack = 1.0 + (level > 0 ? float(1 << level) : 0.0);
  const float klo = z - rad > u_z_near ? slice_of_depth(z - rad) : 0.0;
  const float khi = slice_of_depth(max(z + rad, u_z_near));
  if (klo - slack > u_padded_k) return false;
  const float S = float(u_slab_slices), last = float(u_slabs - 1);
  slabs = ivec2(int(clamp(floor((klo - slack) / S), 0.0, last)),
                int(clamp(floor((khi + slack) / S), 0.0, last)));
  float lo, hi, ia = -1e9, ib = 1e9, ja = -1e9, jb = 1e9;
  if (disc_slope_range(v.x, z, rad, lo, hi)) {
    ia = (lo / u_brick_tan.x + 1.0) * 0.5 * u_size.x - 0.5;
    ib = (hi / u_brick_tan.x + 1.0) * 0.5 * u_size.x - 0.5;
  }
  if (disc_slope_range(v.y, z, rad, lo, hi)) {
    ja = (1.0 - hi / u_brick_tan.y) * 0.5 * u_size.y - 0.5;  // rows grow downwards
    jb = (1.0 - lo / u_brick_tan.y) * 0.5 * u_size.y - 0.5;
  }
  const ivec2 tx = tile_range(ia - (slack - 1.0), ib + (slack - 1.0), u_tiles.x);
  const ivec2 ty = tile_range(ja - (slack - 1.0), jb + (slack - 1.0), u_tiles.y);
  tiles = ivec4(tx, ty);
  return tx.y >= tx.x && ty.y >= ty.x;
}

int brick_of(int tx, int ty, int s) { return (s * u_tiles.y + ty) * u_tiles.x + tx; }
#endif

#if PASS >= 3 && PASS <= 4
// slab_march.h's level_of and is_large, in float.
int level_of(float z, float h) {
  if (!(u_max_cells > 0.0)) return 0;
  const float far = max(min(z + 2.0 * h, slice_depth[u_depths - (1 << kMaxLevel) - 1].x),
                        slice_depth[0].x);
  const float cells = 2.0 * h / (u_kappa * far);
  int level = 0;
  while (level < kMaxLevel && cells > u_max_cells * float(1 << level)) ++level;
  return level;
}

bool is_large(float z, float h, int level) {
  const float nearest = max(z - 2.0 * h, slice_depth[0].x);
  return 2.0 * h > kSlabLargeRadiusCells * float(1 << level) * u_kappa * nearest;
}

// The number of slice depths at or in front of z.
uint bucket_of(float z) {
  int lo = 0, hi = u_depths;
  while (lo < hi) {
    const int mid = (lo + hi) / 2;
    if (slice_depth[mid].x <= z)
      lo = mid + 1;
    else
      hi = mid;
  }
  return uint(lo);
}

// The candidate's (class, bucket) entry, or −1 when its support misses the slices (a level-L
// class takes those meeting its lattice's extra layer too, up to slice u_k_hi + 2^L).
int entry_of(vec3 v, float h) {
  const int level = level_of(v.z, h);
  const int cls = 2 * level + (is_large(v.z, h, level) ? 1 : 0);
  const float z_hi = slice_depth[u_k_hi + (level > 0 ? 1 << level : 0)].x;
  if (!(v.z + 2.0 * h > slice_depth[u_k_lo].x && v.z - 2.0 * h < z_hi)) return -1;
  return cls * (u_depths + 1) + int(bucket_of(v.z - 2.0 * h));
}
#endif

void main() {
  const uint g = gl_WorkGroupID.x, lane = gl_LocalInvocationID.x;
  // The range holding this work group: the last whose group_begin <= g.
  uint lo = u_range_begin, hi = u_range_begin + u_range_count;
  while (hi - lo > 1u) {
    const uint mid = (lo + hi) / 2u;
    if (ranges[mid].group_begin <= g)
      lo = mid;
    else
      hi = mid;
  }
  const uint i = (g - ranges[lo].group_begin) * 64u + lane;
  const bool live = i < ranges[lo].count;
  const uint at = ranges[lo].first + i;  // in the block
  vec3 v = vec3(0.0);
  float h = 1.0;  // as stored
  vec2 md = vec2(0.0);
  bool in_view = false;
  if (live) {
    const vec4 p = part_pos_h[at];
    v = u_rot * p.xyz + ranges[lo].offset.xyz;
    h = p.w;
    md = part_mass_density[at];
    // The frustum and box tests take the smoothing length as stored (world_particles.h).
    in_view = meets_frustum(v, 2.0 * h) && !(u_box != 0 && outside_box(v, 2.0 * h));
  }
#if PASS == 0
  const float inf = 1.0 / 0.0;
  const float he = widened_h(h, v.z), front = v.z - 2.0 * he, back = v.z + 2.0 * he;
  const bool ahead = in_view && v.z > 2.0 * h;  // wholly in front of the eye (opacity_length)
  const bool valued = in_view && u_density != 0;
  s_lo[lane] = in_view ? max(front, back * u_near_ratio) : inf;
  s_lo[64 + lane] = in_view ? front : inf;
  s_lo[128 + lane] = valued ? md.y : inf;
  s_lo[192 + lane] = ahead ? v.x / v.z : inf;
  s_lo[256 + lane] = ahead ? v.y / v.z : inf;
  s_hi[lane] = in_view ? back : 0.0;
  s_hi[64 + lane] = valued ? md.y : -inf;
  s_hi[128 + lane] = ahead ? v.x / v.z : -inf;
  s_hi[192 + lane] = ahead ? v.y / v.z : -inf;
  s_n[lane] = in_view ? 1u : 0u;
  s_n[64 + lane] = ahead ? 1u : 0u;
  barrier();
  for (uint w = 32; w > 0; w >>= 1) {
    if (lane < w) {
      for (uint k = 0; k < 5u; ++k)
        s_lo[64 * k + lane] = min(s_lo[64 * k + lane], s_lo[64 * k + lane + w]);
      for (uint k = 0; k < 4u; ++k)
        s_hi[64 * k + lane] = max(s_hi[64 * k + lane], s_hi[64 * k + lane + w]);
      s_n[lane] += s_n[lane + w];
      s_n[64 + lane] += s_n[64 + lane + w];
    }
    barrier();
  }
  if (lane == 0 && s_n[0] > 0u) {
    // The near plane and the far support back are > 0 for a particle in view: bits order as
    // the values do. The front, densities and slopes may be negative: keys.
    atomicMin(near_bits, floatBitsToUint(s_lo[0]));
    atomicMax(far_bits, floatBitsToUint(s_hi[0]));
    atomicMin(front_key, okey(s_lo[64]));
    atomicAdd(kept, s_n[0]);
    if (u_density != 0) {
      atomicMin(value_lo_key, okey(s_lo[128]));
      atomicMax(value_hi_key, okey(s_hi[64]));
    }
    if (s_n[64] > 0u) {
      atomicMin(u0_key, okey(s_lo[192]));
      atomicMax(u1_key, okey(s_hi[128]));
      atomicMin(v0_key, okey(s_lo[256]));
      atomicMax(v1_key, okey(s_hi[192]));
      atomicAdd(front_kept, s_n[64]);
    }
  }
#elif PASS == 1
  s_lo[lane] = in_view && v.z - 2.0 * h < u_zc ? h : 1.0 / 0.0;
  barrier();
  for (uint w = 32; w > 0; w >>= 1) {
    if (lane < w) s_lo[lane] = min(s_lo[lane], s_lo[lane + w]);
    barrier();
  }
  if (lane == 0 && s_lo[0] < 1.0 / 0.0) atomicMin(h_bits, floatBitsToUint(s_lo[0]));
#elif PASS == 2
  const float w = md.y > 0.0 ? md.x / md.y : 0.0;  // the volume m/ρ
  if (!in_view || !(v.z > 0.0) || !(w > 0.0)) return;
  const float u = v.x / v.z, t = v.y / v.z;
  if (u < u_extent.x || u > u_extent.y || t < u_extent.z || t > u_extent.w) return;
  const float alpha = tf_sample(tf_coordinate(md.y)).a;  // the field's value A = ρ
  if (!(alpha > 0.0)) return;
  const float per_depth = sqrt(1.0 + u * u + t * t) / (u_bin_size.x * u_bin_size.y * v.z * v.z);
  const float add = alpha * w * min(per_depth, u_f0 / (h * h));
  // Cloud-in-cell onto the bin centres, as opacity_length.cpp's split.
  ivec2 b;
  vec2 f;
  const vec2 x = vec2(u, t), x0 = u_extent.xz;
  for (int a = 0; a < 2; ++a) {
    const float c = u_bin_size[a] > 0.0 ? (x[a] - x0[a]) / u_bin_size[a] - 0.5 : 0.0;
    b[a] = clamp(int(floor(c)), 0, u_bins - 1);
    f[a] = clamp(c - float(b[a]), 0.0, 1.0);
    if (c <= 0.0 || b[a] == u_bins - 1) f[a] = 0.0;
  }
  const int i1 = min(b.x + 1, u_bins - 1), j1 = min(b.y + 1, u_bins - 1);
  ADD_BIN(b.y * u_bins + b.x, add * (1.0 - f.x) * (1.0 - f.y));
  ADD_BIN(b.y * u_bins + i1, add * f.x * (1.0 - f.y));
  ADD_BIN(j1 * u_bins + b.x, add * (1.0 - f.x) * f.y);
  ADD_BIN(j1 * u_bins + i1, add * f.x * f.y);
#elif PASS <= 4
  if (!in_view) return;
  const float he = widened_h(h, v.z);
  const int e = entry_of(v, he);
  if (e < 0) return;
#if PASS == 3
  atomicAdd(bucket_count[e], 1u);
  atomicMax(bucket_back_bits[e], floatBitsToUint(v.z + 2.0 * he));  // > 0: a candidate's back
#else
  const uint k = atomicAdd(bucket_cursor[e], 1u);
  out_pos_h[k] = vec4(v, he);
  out_weight[k] = vec2(md.x, u_weights != 0 ? md.x / md.y : 0.0);
#endif
#else
  if (!in_view) return;
  const float he = widened_h(h, v.z);
  ivec4 t;
  ivec2 sl;
  int P;
  if (!reach_of(v, he, t, sl, P)) return;
#if PASS == 5
  const uint bits = floatBitsToUint(he);  // > 0: bits order as the values do
  for (int s = sl.x; s <= sl.y; ++s)
    for (int ty = t.z; ty <= t.w; ++ty)
      for (int tx = t.x; tx <= t.y; ++tx) atomicMin(brick_h_bits[brick_of(tx, ty, s)], bits);
#else
  // The levels of the bricks it reaches (none empty: it set their h_min).
  uint mask = 0u;
  for (int s = sl.x; s <= sl.y; ++s)
    for (int ty = t.z; ty <= t.w; ++ty)
      for (int tx = t.x; tx <= t.y; ++tx) {
        const int l = brick_level[brick_of(tx, ty, s)];
        if (l >= 0) mask |= 1u << uint(l);
      }
  const float nearest = max(v.z - 2.0 * he, u_z_near);
  const bool finer = (mask & ((1u << uint(P)) - 1u)) != 0u;  // reaches bricks finer than P
#if PASS == 6
  if (P > 0 && finer) atomicAdd(interpolated_count, 1u);
#endif
  for (int c = 0; c <= kBrickLevels; ++c) {
    // c < kBrickLevels: exact in the bricks of level c >= P; c = kBrickLevels: the LOD lattice
    // of level P, for the finer bricks it reaches.
    const bool lod = c == kBrickLevels;
    const int level = lod ? P : c;
    if (lod ? !finer : (level < P || (mask & (1u << uint(level))) == 0u)) continue;
    const bool large =
        2.0 * he > kBrickLargeRadiusCells * float(1 << level) * u_kappa * nearest;
    const int cls = ((lod ? kBrickLevels : 0) + level) * 2 + (large ? 1 : 0);
    const int e = cls * u_slabs + sl.x;
#if PASS == 6
    atomicAdd(bucket_count[e], 1u);
    atomicMax(bucket_back_bits[e], uint(sl.y));
#else
    const uint k = atomicAdd(bucket_cursor[e], 1u);
    out_pos_h[k] = vec4(v, he);
    out_weight[k] = vec2(md.x, u_weights != 0 ? md.x / md.y : 0.0);
#endif
  }
#endif
#endif
}
