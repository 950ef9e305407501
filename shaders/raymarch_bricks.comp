#version 450
// Ray casting of one slab of the data-adaptive grid: one invocation per pixel ray, one work group
// per listed tile (so a group shares its brick and level), marching the brick of its tile at the brick's
// lattice exactly as runtime/core/brick_march.h (and reference_adaptive.cpp) define: samples at
// the lattice slices, bilinear between lattice columns; segments composited as compositing.glsl;
// iso normals only at crossings (Blinn–Phong, deferred below). Only the tiles whose brick is
// non-empty and which still have live rays are listed (tile_list): on llvmpipe a work group costs
// some 60 µs even when it returns at once, so dispatching every tile of every slab cost as much
// as the marching. Each group writes how many of its rays stay live (tile_live), which the host
// sums to stop after the last live ray and uses to leave finished tiles out of later slabs.
// MODE: 1 dvr, 2 iso, 3 mixed. UNIFORM_NEIGHBOURHOOD: the listed tiles' neighbours all have
// their level or are empty. NORMALIZE: field = num/den. COVERAGE: den is the coverage C,
// fading segment and surface opacities (compositing.glsl).
layout(local_size_x = 16, local_size_y = 16) in;

layout(std430, binding = 2) readonly buffer Numerator { float num[]; };
layout(std430, binding = 3) readonly buffer Denominator { float den[]; };
layout(std430, binding = 5) buffer RayColour { vec4 ray_state[]; };  // premultiplied rgb, T
layout(std430, binding = 12) readonly buffer TileList { int tile_list[]; };
uniform int u_list_first;  // this dispatch's first entry of tile_list
layout(std430, binding = 13) writeonly buffer TileLive { int tile_live[]; };
shared uint group_live;

#include "common/grid.glsl"
#include "common/bricks.glsl"
#include "common/transfer.glsl"
#include "common/compositing.glsl"

uniform int u_k0;           // first grid slice of the slab
uniform int u_slices;       // slices of the whole grid
uniform float u_log_ratio;  // ln ρ: ∂z/∂k = z ln ρ in the geometric part
uniform float u_z_uniform;  // slices evenly spaced by u_delta up to this depth (u_delta 0: none)
uniform float u_delta;
uniform float u_emission, u_absorption, u_min_transmittance;
uniform int u_iso_count;
uniform float u_iso[8];
uniform float u_iso_opacity;

// The ray's column in its brick's lattice: the first of its 4 lattice columns at slice 0, the
// bilinear weights and the step between slices, all constant along the ray (lattice_bilinear()
// per sample recomputed them, a tenth of a DVR sample's cost on llvmpipe).
struct RayColumn {
  int base, row, plane;  // index of column (c.x, c.y) at K = 0; +1 row; +1 slice
  vec2 t;
};
RayColumn ray_column(int level, int i, int j) {
  const float st = float(1 << level);
  const ivec3 d = lattice_dims(level);
  const vec2 u = vec2(float(i), float(j)) / st;
  const ivec2 c = clamp(ivec2(floor(u)), ivec2(0), d.xy - 2);
  RayColumn rc;
  rc.t = clamp(u - vec2(c), 0.0, 1.0);
  rc.base = lattice_index(level, ivec3(c, 0));
  rc.row = d.x;
  rc.plane = d.x * d.y;
  return rc;
}

// The field at lattice slice K of the ray's brick and, with COVERAGE, the coverage (else 1):
// lattice_bilinear() at the ray's column.
float sample_ray(const RayColumn col, int level, int i, int j, int K, out float cov) {
  const int k = u_k0 + (K << depth_level(level));
#if COVERAGE
  cov = 0.0;
#else
  cov = 1.0;
#endif
  if (outside_box(i, j, k)) return 0.0;
  const int i00 = col.base + K * col.plane, i01 = i00 + col.row;
#if DENOMINATOR
  const vec2 a = mix(vec2(num[i00], den[i00]), vec2(num[i00 + 1], den[i00 + 1]), col.t.x);
  const vec2 b = mix(vec2(num[i01], den[i01]), vec2(num[i01 + 1], den[i01 + 1]), col.t.x);
  const vec2 sums = mix(a, b, col.t.y);
#else
  const vec2 sums = vec2(
      mix(mix(num[i00], num[i00 + 1], col.t.x), mix(num[i01], num[i01 + 1], col.t.x), col.t.y),
      0.0);
#endif
#if COVERAGE
  cov = sums.y;
#endif
  return field_of_sums(sums);
}

void volume(inout vec4 ray, float value, float c0, float c1, float len) {
  const vec4 c = tf_sample(tf_coordinate(value));
#if COVERAGE
  const float alpha = segment_opacity(c.a, c0, c1);
#else
  const float alpha = c.a;
#endif
  composite_segment(ray, u_emission * alpha * c.rgb, u_absorption * alpha, len);
}

#if MODE != 1
// The adaptive field at column (x, y) and lattice slice K of the ray's level: from the brick
// containing (x, y) — bilinearly (4 reads) when it has the ray's level, as is usual, else
// trilinearly in its own lattice (the field is continuous, so which containing brick answers
// does not matter).
float field_near(int level, int x, int y, int K) {
  const int other = level_of_tile(tile_of_index(float(x), u_tiles.x),
                                  tile_of_index(float(y), u_tiles.y));
  if (other < 0) return 0.0;
  if (other == level) return field_of_sums(lattice_bilinear(level, float(x), float(y), K));
  return field_of_sums(lattice_sums(other, float(x), float(y), float(K << depth_level(level))));
}

// Lateral index-space differences of the adaptive field at (i, j) and lattice slice K, step
// st = 2^level (one-sided where i ± st leaves the padded grid), as brick_march.h defines them.
vec2 lateral_difference(int i, int j, int K, int level) {
  const int st = 1 << level;
  const ivec2 hi = ivec2(kTile * u_tiles.x, kTile * u_tiles.y);
  vec2 g = vec2(0.0);
  for (int axis = 0; axis < 2; ++axis) {
    const ivec2 e = axis == 0 ? ivec2(st, 0) : ivec2(0, st);
    const int x = axis == 0 ? i : j;
    const bool lo_ok = x - st >= 0, hi_ok = x + st <= (axis == 0 ? hi.x : hi.y);
    const ivec2 a = lo_ok ? ivec2(i, j) - e : ivec2(i, j);
    const ivec2 b = hi_ok ? ivec2(i, j) + e : ivec2(i, j);
    const int steps = (lo_ok ? 1 : 0) + (hi_ok ? 1 : 0);
    if (steps == 0) continue;
#if UNIFORM_NEIGHBOURHOOD
    // Every brick beside the tile has its level or is empty (the host lists such tiles
    // separately): field_near() is then the level's own lattice wherever a difference reaches,
    // since an empty brick's part of it is 0 (no particle reaches the brick or its faces). A
    // variant rather than a branch: llvmpipe runs both sides of a branch (its lanes step in
    // lockstep), which doubled the cost of the normals.
    const float diff = field_of_sums(lattice_bilinear(level, float(b.x), float(b.y), K)) -
                       field_of_sums(lattice_bilinear(level, float(a.x), float(a.y), K));
#else
    const float diff = field_near(level, b.x, b.y, K) - field_near(level, a.x, a.y, K);
#endif
    g[axis] = diff / float(steps * st);
  }
  return g;
}

// Deferred shading: a surface's contribution T·α·blinn_phong(colour, n̂·l̂) is linear in its shade
// and its transmittance step does not depend on the normal, so a crossing is held (colour,
// weight T·α; slab-local slice of the segment start, f, ∂s/∂k) and shaded after the march, or
// when the next crossing comes. The lanes of a SIMD group (llvmpipe runs 8 in lockstep) then
// evaluate their normals together once, instead of every step in which some lane crosses running
// the gradient for the whole group. One held crossing in scalars: private arrays indexed at run
// time are spilled to memory on llvmpipe, which costs more than the divergence.
vec4 held_colour = vec4(0.0);
vec3 held_where = vec3(0.0);
bool held = false;

void shade_held(inout vec4 ray, int i, int j, int level, vec3 light) {
  if (!held) return;
  const int dl = depth_level(level), K = int(held_where.x) >> dl;
  const vec2 da = lateral_difference(i, j, K, level);
  const vec2 db = lateral_difference(i, j, K + 1, level);
  const vec2 glat = mix(da, db, held_where.y);
  const vec2 zd = depth_and_derivative(float(u_k0) + held_where.x + held_where.y * float(1 << dl),
                                       u_z_uniform, u_delta, u_log_ratio);
  const vec3 nrm = index_to_view_gradient(i, j, zd, vec3(glat, held_where.z));
  const float nl = length(nrm);
  ray.rgb += held_colour.a * blinn_phong(held_colour.rgb, nl > 0.0 ? dot(nrm / nl, light) : 1.0);
  held = false;
}
#endif

// Marches ray ij through its (non-empty) brick of level `level`; true while the ray is live.
bool march(const ivec2 ij, const int level) {
  if (ij.x >= u_grid.x || ij.y >= u_grid.y) return false;
  const int r = ij.y * u_grid.x + ij.x;
  vec4 carried = ray_state[r];
  if (transmittance(carried) < u_min_transmittance) return false;  // terminated in an earlier slab
  // Depth step sz (brick_grid.h: finer than the lateral step 2^level).
  const int sz = 1 << depth_level(level), nk = u_slab_slices / sz;
  const int last = u_slices - 1;
  const vec3 d = vec3(grid_u(float(ij.x)), grid_v(float(ij.y)), 1.0);
  const float dlen = length(d);
  const vec3 light = -d / dlen;
  // Blocked summation as in raymarch_slab.comp: the slab's colour from zero, added once.
  vec4 ray = vec4(0.0, 0.0, 0.0, carried.a);
  const RayColumn col = ray_column(level, ij.x, ij.y);
  float ca;
  float sa = sample_ray(col, level, ij.x, ij.y, 0, ca);
  float s_before = sa;  // the sample before sa (sa itself at the brick's first slice)
  for (int m = 1; m <= nk; ++m) {
    const int ka = u_k0 + (m - 1) * sz, kb = ka + sz;
    if (ka >= last) break;
    float cb;
    const float sb = sample_ray(col, level, ij.x, ij.y, m, cb);
    const float len = dlen * (slice_depth[kb].x - slice_depth[ka].x);
    const float mean = 0.5 * (sa + sb);
#if MODE == 1
    volume(ray, mean, ca, cb, len);
#else
    // Crossings in order of (f, index) — the reference's stable sort by f — picked one at a time
    // (private arrays indexed at run time are spilled to memory on llvmpipe).
    float done = 0.0, f_last = -1.0;
    int c_last = -1;
    for (;;) {
      float f_best = 2.0, v_best = 0.0;
      int c_best = -1;
      for (int c = 0; c < u_iso_count; ++c) {
        const float v = u_iso[c], a = sa - v, b = sb - v;
        if (!((a < 0.0 && b >= 0.0) || (a > 0.0 && b <= 0.0))) continue;
        const float f = (v - sa) / (sb - sa);
        const bool after = f > f_last || (f == f_last && c > c_last);
        if (after && (f < f_best || (f == f_best && c < c_best))) {
          f_best = f;
          v_best = v;
          c_best = c;
        }
      }
      if (c_best < 0) break;
      f_last = f_best;
      c_last = c_best;
#if MODE == 3
      volume(ray, mean, ca, cb, (f_best - done) * len);
      done = f_best;
#endif
#if COVERAGE
      const float opacity = crossing_opacity(u_iso_opacity, ca, cb, f_best);
#else
      const float opacity = u_iso_opacity;
#endif
      shade_held(ray, ij.x, ij.y, level, light);
      // Depth differences at both samples: central inside the brick, one-sided at its faces.
      float c_after;
      const float s_after = m < nk ? sample_ray(col, level, ij.x, ij.y, m + 1, c_after) : sb;
      const float dka = m > 1 ? (sb - s_before) / (2.0 * float(sz)) : (sb - sa) / float(sz);
      const float dkb = m < nk ? (s_after - sa) / (2.0 * float(sz)) : (sb - sa) / float(sz);
      held_colour = vec4(tf_sample(tf_coordinate(v_best)).rgb, transmittance(ray) * opacity);
      held_where = vec3(float((m - 1) * sz), f_best, mix(dka, dkb, f_best));
      held = true;
      ray.a += transmittance(ray) * opacity;
    }
#if MODE == 3
    volume(ray, mean, ca, cb, (1.0 - done) * len);
#endif
#endif
    s_before = sa;
    sa = sb;
    ca = cb;
    if (transmittance(ray) < u_min_transmittance) break;  // early ray termination
  }
#if MODE != 1
  shade_held(ray, ij.x, ij.y, level, light);
#endif
  ray_state[r] = vec4(carried.rgb + ray.rgb, ray.a);
  return transmittance(ray) >= u_min_transmittance;
}

void main() {
  const int tile = tile_list[u_list_first + int(gl_WorkGroupID.x)];
  const ivec2 t = ivec2(tile % u_tiles.x, tile / u_tiles.x);
  if (gl_LocalInvocationIndex == 0) group_live = 0u;
  barrier();
  if (march(t * kTile + ivec2(gl_LocalInvocationID.xy), level_of_tile(t.x, t.y)))
    atomicAdd(group_live, 1u);
  barrier();
  if (gl_LocalInvocationIndex == 0) tile_live[tile] = int(group_live);
}
