#version 450
// Ray casting of one slab: one invocation per grid column (= pixel ray), front to back over the
// slab's slices [u_k0, u_k1), compositing each segment [k−1, k] exactly as
// runtime/core/compositing.h: value s̄ = (s_{k−1} + s_k)/2, TF lookup, emission-absorption with
// L = (z_k − z_{k−1})·|d|; iso crossings at f = (v − s_{k−1})/(s_k − s_{k−1}) with normals from
// central differences in index space mapped through J^{-T}. The segment that crosses into this
// slab uses the previous slab's last vertex (value + view gradient) carried in ray_last.
// MODE: 1 dvr, 2 iso, 3 mixed. NORMALIZE: field = num/den (0 where den = 0). COVERAGE: den is the
// coverage C, fading segment and surface opacities (compositing.h); the previous slab's last
// vertex's C is carried in ray_coverage.
layout(local_size_x = 8, local_size_y = 8) in;

#include "common/grid.glsl"
#include "common/transfer.glsl"
#include "common/compositing.glsl"

layout(std430, binding = 2) readonly buffer Numerator { float num[]; };
layout(std430, binding = 3) readonly buffer Denominator { float den[]; };
layout(std430, binding = 5) buffer RayColour { vec4 ray_state[]; };  // premultiplied rgb, T
layout(std430, binding = 6) buffer RayLast { vec4 ray_last[]; };     // value, view gradient
#if COVERAGE
layout(std430, binding = 7) buffer RayCoverage { float ray_coverage[]; };  // C of the last vertex
#endif
layout(binding = 0, offset = 0) uniform atomic_uint active_rays;

uniform int u_k0, u_k1;     // slab slices [k0, k1); held slices start at k0
uniform int u_slices;       // slices of the whole grid
uniform float u_log_ratio;  // ln ρ: ∂z/∂k = z ln ρ in the geometric part
uniform float u_z_uniform;  // slices evenly spaced by u_delta up to this depth (u_delta 0: none)
uniform float u_delta;
uniform float u_emission, u_absorption, u_min_transmittance;
uniform int u_iso_count;
uniform float u_iso[8];
uniform float u_iso_opacity;

float field(int i, int j, int k) {
  if (outside_box(i, j, k)) return 0.0;
  const int idx = ((k - u_k0) * u_grid.y + j) * u_grid.x + i;
#if NORMALIZE
  const float d = den[idx];
  return d > 0.0 ? num[idx] / d : 0.0;
#else
  return num[idx];
#endif
}

// Coverage at vertex (i, j, k), 0 outside the box like the field; 1 (no fading) without COVERAGE.
float coverage(int i, int j, int k) {
#if COVERAGE
  if (outside_box(i, j, k)) return 0.0;
  return den[((k - u_k0) * u_grid.y + j) * u_grid.x + i];
#else
  return 1.0;
#endif
}

#if MODE != 1
// ∇_view f at vertex (i, j, k): differences in index space (one-sided at the grid boundary),
// mapped by J^{-T}; `prev` is f(i, j, k−1) when k − 1 lies in the previous slab.
vec3 gradient(int i, int j, int k, float centre, float prev) {
  float gi = 0.0, gj = 0.0, gk = 0.0;
  if (u_grid.x > 1) {
    if (i == 0) gi = field(1, j, k) - centre;
    else if (i == u_grid.x - 1) gi = centre - field(i - 1, j, k);
    else gi = 0.5 * (field(i + 1, j, k) - field(i - 1, j, k));
  }
  if (u_grid.y > 1) {
    if (j == 0) gj = field(i, 1, k) - centre;
    else if (j == u_grid.y - 1) gj = centre - field(i, j - 1, k);
    else gj = 0.5 * (field(i, j + 1, k) - field(i, j - 1, k));
  }
  const float below = (k == 0) ? 0.0 : (k == u_k0 ? prev : field(i, j, k - 1));
  if (k == 0) gk = field(i, j, 1) - centre;
  else if (k == u_slices - 1) gk = centre - below;
  else gk = 0.5 * (field(i, j, k + 1) - below);
  // J columns: (du z, 0, 0), (0, dv z, 0), (u dz, v dz, dz); solve J^T x = g.
  const float z = slice_depth[k].x;
  const float dzk = (u_delta > 0.0 && z <= u_z_uniform) ? u_delta : z * u_log_ratio;
  const float du = 2.0 * u_tan.x / float(u_grid.x), dv = -2.0 * u_tan.y / float(u_grid.y);
  const float x0 = gi / (du * z), x1 = gj / (dv * z);
  const float x2 = (gk - grid_u(float(i)) * dzk * x0 - grid_v(float(j)) * dzk * x1) / dzk;
  return vec3(x0, x1, x2);
}
#endif

// Segment of value `value` and coverages c0, c1 at its ends.
void volume(inout vec4 ray, float value, float c0, float c1, float len) {
  // ε = emission·α·rgb, σ = absorption·α (compositing.h): transparent regions emit nothing.
  const vec4 c = tf_sample(tf_coordinate(value));
#if COVERAGE
  const float alpha = segment_opacity(c.a, c0, c1);
#else
  const float alpha = c.a;
#endif
  composite_segment(ray, u_emission * alpha * c.rgb, u_absorption * alpha, len);
}

void surface(inout vec4 ray, float v, vec3 n, vec3 light, float opacity) {
  const float nl = length(n);
  // A vanishing gradient (no defined normal) is shaded as if facing the light, as the reference.
  const float n_dot_l = nl > 0.0 ? dot(n / nl, light) : 1.0;
  composite_surface(ray, blinn_phong(tf_sample(tf_coordinate(v)).rgb, n_dot_l), opacity);
}

void segment(inout vec4 ray, float s0, float s1, float c0, float c1, vec3 g0, vec3 g1, float len,
             vec3 light) {
  const float mean = 0.5 * (s0 + s1);
#if MODE == 1
  volume(ray, mean, c0, c1, len);
#else
  // Crossings of each iso value, in order of f (insertion sort; at most 8 values).
  float fs[8];
  float vs[8];
  int n = 0;
  for (int c = 0; c < u_iso_count; ++c) {
    const float v = u_iso[c], a = s0 - v, b = s1 - v;
    if (!((a < 0.0 && b >= 0.0) || (a > 0.0 && b <= 0.0))) continue;
    const float f = (v - s0) / (s1 - s0);
    int m = n++;
    while (m > 0 && fs[m - 1] > f) {
      fs[m] = fs[m - 1];
      vs[m] = vs[m - 1];
      --m;
    }
    fs[m] = f;
    vs[m] = v;
  }
  float done = 0.0;
  for (int c = 0; c < n; ++c) {
#if MODE == 3
    volume(ray, mean, c0, c1, (fs[c] - done) * len);
    done = fs[c];
#endif
#if COVERAGE
    const float opacity = crossing_opacity(u_iso_opacity, c0, c1, fs[c]);
#else
    const float opacity = u_iso_opacity;
#endif
    surface(ray, vs[c], mix(g0, g1, fs[c]), light, opacity);
  }
#if MODE == 3
  volume(ray, mean, c0, c1, (1.0 - done) * len);
#endif
#endif
}

void main() {
  const ivec2 ij = ivec2(gl_GlobalInvocationID.xy);
  if (ij.x >= u_grid.x || ij.y >= u_grid.y) return;
  const int r = ij.y * u_grid.x + ij.x;
  const vec4 carried = ray_state[r];
  if (transmittance(carried) < u_min_transmittance) return;  // terminated in an earlier slab
  // Blocked summation: the slab's colour is summed from zero and added to the carried colour
  // once, so the float sum over thousands of segments errs by ~(slab + slab count)·u rather than
  // ~(segment count)·u.
  vec4 ray = vec4(0.0, 0.0, 0.0, carried.a);
  vec4 last = ray_last[r];
#if COVERAGE
  float last_c = ray_coverage[r];
#else
  float last_c = 1.0;
#endif
  const vec3 d = vec3(grid_u(float(ij.x)), grid_v(float(ij.y)), 1.0);
  const float dlen = length(d);
  const vec3 light = -d / dlen;
  for (int k = u_k0; k < u_k1; ++k) {
    const float s = field(ij.x, ij.y, k);
#if MODE != 1
    const vec3 g = gradient(ij.x, ij.y, k, s, last.x);
#else
    const vec3 g = vec3(0.0);
#endif
    const float c = coverage(ij.x, ij.y, k);
    if (k > 0) segment(ray, last.x, s, last_c, c, last.yzw, g, slice_depth[k - 1].y * dlen, light);
    last = vec4(s, g);
    last_c = c;
    if (transmittance(ray) < u_min_transmittance) break;  // early ray termination
  }
  ray_state[r] = vec4(carried.rgb + ray.rgb, ray.a);
  ray_last[r] = last;
#if COVERAGE
  ray_coverage[r] = last_c;
#endif
  if (transmittance(ray) >= u_min_transmittance) atomicCounterIncrement(active_rays);
}
