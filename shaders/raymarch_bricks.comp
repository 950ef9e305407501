#version 450
// Ray casting of one slab of the data-adaptive grid: one invocation per pixel ray, one work group
// per tile (so a group shares its brick and level), marching the brick of its tile at the brick's
// lattice exactly as runtime/core/brick_march.h (and reference_adaptive.cpp) define: samples at
// the lattice slices, bilinear between lattice columns; segments composited as compositing.glsl;
// iso normals only at crossings. Empty bricks are skipped. MODE: 1 dvr, 2 iso, 3 mixed.
layout(local_size_x = 16, local_size_y = 16) in;

layout(std430, binding = 2) readonly buffer Numerator { float num[]; };
layout(std430, binding = 3) readonly buffer Denominator { float den[]; };
layout(std430, binding = 5) buffer RayColour { vec4 ray_state[]; };  // premultiplied rgb, T
layout(binding = 0, offset = 0) uniform atomic_uint active_rays;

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

float sample_ray(int level, int i, int j, int K) {
  const int k = u_k0 + K * (1 << level);
  if (outside_box(i, j, k)) return 0.0;
  return field_of_sums(lattice_sums(level, float(i), float(j), float(K << level)));
}

void volume(inout vec4 ray, float value, float len) {
  const vec4 c = tf_sample(tf_coordinate(value));
  composite_segment(ray, u_emission * c.a * c.rgb, u_absorption * c.a, len);
}

#if MODE != 1
// Lateral index-space differences of the adaptive field at (i, j, slab-local slice k), step st
// (one-sided where i ± st leaves the padded grid).
vec2 lateral_difference(int i, int j, float k, int st) {
  const int ci = kTile * u_tiles.x, cj = kTile * u_tiles.y;
  float di = 0.0, dj = 0.0;
  const bool il = i - st >= 0, ih = i + st <= ci, jl = j - st >= 0, jh = j + st <= cj;
  const float fi = float(i), fj = float(j), s = float(st);
  if (il && ih) di = (adaptive_field(fi + s, fj, k) - adaptive_field(fi - s, fj, k)) / (2.0 * s);
  else if (ih) di = (adaptive_field(fi + s, fj, k) - adaptive_field(fi, fj, k)) / s;
  else if (il) di = (adaptive_field(fi, fj, k) - adaptive_field(fi - s, fj, k)) / s;
  if (jl && jh) dj = (adaptive_field(fi, fj + s, k) - adaptive_field(fi, fj - s, k)) / (2.0 * s);
  else if (jh) dj = (adaptive_field(fi, fj + s, k) - adaptive_field(fi, fj, k)) / s;
  else if (jl) dj = (adaptive_field(fi, fj, k) - adaptive_field(fi, fj - s, k)) / s;
  return vec2(di, dj);
}

#endif

void main() {
  const ivec2 ij = ivec2(gl_GlobalInvocationID.xy);
  if (ij.x >= u_grid.x || ij.y >= u_grid.y) return;
  const int r = ij.y * u_grid.x + ij.x;
  vec4 carried = ray_state[r];
  if (carried.a < u_min_transmittance) return;  // terminated in an earlier slab
  const int level = level_of_tile(ij.x / kTile, ij.y / kTile);
  if (level < 0) {  // empty brick: nothing to composite
    atomicCounterIncrement(active_rays);
    return;
  }
  const int st = 1 << level, nk = u_slab_slices >> level, last = u_slices - 1;
  const vec3 d = vec3(grid_u(float(ij.x)), grid_v(float(ij.y)), 1.0);
  const float dlen = length(d);
  const vec3 light = -d / dlen;
  // Blocked summation as in raymarch_slab.comp: the slab's colour from zero, added once.
  vec4 ray = vec4(0.0, 0.0, 0.0, carried.a);
  float sa = sample_ray(level, ij.x, ij.y, 0);
  for (int m = 1; m <= nk; ++m) {
    const int ka = u_k0 + (m - 1) * st, kb = ka + st;
    if (ka >= last) break;
    const float sb = sample_ray(level, ij.x, ij.y, m);
    const float len = dlen * (slice_depth[kb].x - slice_depth[ka].x);
    const float mean = 0.5 * (sa + sb);
#if MODE == 1
    volume(ray, mean, len);
#else
    float fs[8];
    float vs[8];
    int n = 0;
    for (int c = 0; c < u_iso_count; ++c) {
      const float v = u_iso[c], a = sa - v, b = sb - v;
      if (!((a < 0.0 && b >= 0.0) || (a > 0.0 && b <= 0.0))) continue;
      const float f = (v - sa) / (sb - sa);
      int q = n++;
      while (q > 0 && fs[q - 1] > f) {
        fs[q] = fs[q - 1];
        vs[q] = vs[q - 1];
        --q;
      }
      fs[q] = f;
      vs[q] = v;
    }
    if (n == 0) {
#if MODE == 3
      volume(ray, mean, len);
#endif
    } else {
      const vec2 da = lateral_difference(ij.x, ij.y, float((m - 1) * st), st);
      const vec2 db = lateral_difference(ij.x, ij.y, float(m * st), st);
      float done = 0.0;
      for (int c = 0; c < n; ++c) {
#if MODE == 3
        volume(ray, mean, (fs[c] - done) * len);
        done = fs[c];
#endif
        const vec2 glat = mix(da, db, fs[c]);
        const vec2 zd = depth_and_derivative(float(ka) + fs[c] * float(st), u_z_uniform, u_delta,
                                             u_log_ratio);
        const vec3 nrm = index_to_view_gradient(ij.x, ij.y, zd, vec3(glat, (sb - sa) / float(st)));
        const float nl = length(nrm);
        const float shade = headlight_shade(nl > 0.0 ? dot(nrm / nl, light) : 1.0);
        composite_surface(ray, tf_sample(tf_coordinate(vs[c])).rgb * shade, u_iso_opacity);
      }
#if MODE == 3
      volume(ray, mean, (1.0 - done) * len);
#endif
    }
#endif
    sa = sb;
    if (ray.a < u_min_transmittance) break;  // early ray termination
  }
  ray_state[r] = vec4(carried.rgb + ray.rgb, ray.a);
  if (ray.a >= u_min_transmittance) atomicCounterIncrement(active_rays);
}
