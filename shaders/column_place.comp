#version 450
// Column mode over resident parts (runtime/gl/resident_column.cpp): the host preparation of
// runtime/core/column_splats.cpp (place_block) and the depth fit (runtime/core/depth_fit.h), in
// float on the GPU. One dispatch covers the ranges of parts an arena block holds
// (gpu_node_cache.h): a table gives each range its particles, its first work group and its
// part's view-space offset. PASS selects:
//   0  the depth range: min over particles in view of max(z − 2h, (z + 2h)·ratio), max z + 2h,
//      and how many are in view;
//   1  the splats' count per bucket (2·level + clipped), the (particle, pixel) pairs and the
//      level-of-detail error weight, per work group;
//   2  the splats written to their buckets' places (cursors from the host's prefix of pass 1).
// A bucket's splats come in the work groups' order of arrival: the float sums of a pixel may
// differ in their last bits from one frame to the next.

layout(local_size_x = 64) in;

layout(std430, binding = 0) readonly buffer Positions { vec4 part_pos_h[]; };  // − origin, h
#if PASS >= 1
layout(std430, binding = 1) readonly buffer Masses { vec2 part_mass_density[]; };
layout(std430, binding = 2) buffer Buckets { uint bucket_count[]; };  // 1: counts, 2: cursors
#endif
#if PASS == 0
layout(std430, binding = 3) buffer Depth { uint near_bits, far_bits, kept; };
#endif
#if PASS == 1
layout(std430, binding = 3) writeonly buffer Partials { uvec2 partial[]; };  // pairs, error²
#endif
// Particles [first, first + count) of the block, from work group group_begin of the dispatch
// on, 64 a group; offset: the view-space position of the part's origin (its shift included).
struct Range {
  uint first, count, group_begin, pad;
  vec4 offset;
};
layout(std430, binding = 4) readonly buffer Ranges { Range ranges[]; };
#if PASS == 2
layout(std430, binding = 5) writeonly buffer OutPositions { vec4 out_pos_h[]; };
layout(std430, binding = 6) writeonly buffer OutBoxes { vec4 out_box[]; };
layout(std430, binding = 7) writeonly buffer OutWeights { float out_q[]; };
#endif

const int kMaxLevels = 32;

uniform uint u_range_begin, u_range_count;  // this dispatch's ranges of the table
uniform mat3 u_rot;         // world → view rotation (columns: the view axes' world components)
uniform uint u_group_base;  // pass 1: this dispatch's first entry of Partials

uniform vec2 u_size;       // W, H
uniform vec2 u_slope;      // pixels per unit slope: sx, sy
uniform vec4 u_frustum;    // tan_x, tan_y, 1/√(1 + tan_x²), 1/√(1 + tan_y²)
uniform float u_kappa;     // the pixel angle
uniform float u_min_h_cells;
uniform float u_near_ratio;  // pass 0
uniform vec2 u_depth;        // z_near, z_far
uniform int u_box;           // 1: a periodic box clips the supports
uniform vec3 u_box_origin;
uniform mat3 u_box_axes;     // columns: the box axes in view space
uniform float u_box_size;
uniform float u_r_max;       // splat_max_radius_px
uniform int u_max_level;
uniform float u_radius[kMaxLevels];  // level thresholds T_L (column_splats.cpp's LevelRule)
uniform float u_sine2[kMaxLevels];   // sin²(κ T_L)
uniform float u_eps2[257];           // ColumnLodError's table over s ∈ [0, r_max]
uniform float u_eps_inv_step;

shared uint s_hist[2 * kMaxLevels];
shared uint s_base[2 * kMaxLevels];
shared uint s_pairs[64];
shared float s_error[64];
shared uint s_kept[64];
shared float s_near[64], s_far[64];

float widened_h(float h, float z) {
  const float floor_h = u_min_h_cells * u_kappa * z;
  return h > floor_h ? h : floor_h;
}

bool meets_frustum(vec3 v, float r) {
  const float tx = u_frustum.x, ty = u_frustum.y, nx = u_frustum.z, ny = u_frustum.w;
  return !(v.z + r <= 0.0) && !((v.x - tx * v.z) * nx > r) && !((-v.x - tx * v.z) * nx > r) &&
         !((v.y - ty * v.z) * ny > r) && !((-v.y - ty * v.z) * ny > r);
}

vec3 box_local(vec3 v) { return transpose(u_box_axes) * (v - u_box_origin); }

bool outside_box(vec3 v, float r) {
  const vec3 c = box_local(v);
  return any(lessThanEqual(c + r, vec3(0.0))) || any(greaterThanEqual(c - r, vec3(u_box_size)));
}

bool crosses_box(vec3 v, float r) {
  const vec3 c = box_local(v);
  return any(lessThan(c - r, vec3(0.0))) || any(greaterThan(c + r, vec3(u_box_size)));
}

float level_margin(int l) {
  int m = 0;
  for (int k = 1; k <= l; ++k) {
    m = 4 + m / 2;
    m += m % 2;
  }
  return float(m);
}

vec2 level_size(int l) {
  const int f = (1 << l) - 1;
  return vec2((ivec2(u_size) + f) >> l) + 2.0 * level_margin(l);
}

float eps2(float s) {
  const float x = s * u_eps_inv_step;
  const int i = x < 256.0 ? int(x) : 255;
  const float t = min(x - float(i), 1.0);
  return u_eps2[i] + t * (u_eps2[i + 1] - u_eps2[i]);
}

float centres_in(float a, float b) { return max(ceil(b - 0.5) - ceil(a - 0.5), 0.0); }

// A particle's splat: bucket (−1: none), box in level pixels, and the error and pair figures.
struct Splat {
  int bucket;
  vec4 box;
  vec4 pos_h;
  float pairs, error2;
};

Splat place(vec3 v, float h, float q, bool in_view) {
  Splat s;
  s.bucket = -1;
  s.pairs = 0.0;
  s.error2 = 0.0;
  if (!in_view) return s;
  const float rho = 2.0 * h, r2 = rho * rho, d2 = dot(v, v);
  const bool cut = u_box != 0 && crosses_box(v, rho);
  // Bounded footprints only where float keeps z² − ρ² apart from 0; the others take the whole
  // image at the level of their angular radius, as in double below z = ρ(1 + 1e-9).
  const bool bounded = v.z > rho * (1.0 + 1e-5);
  const float big = 1e30, cx = 0.5 * u_size.x, cy = 0.5 * u_size.y;
  float x0 = -big, x1 = big, y0 = -big, y1 = big, radius = 0.5 * max(u_size.x, u_size.y);
  if (bounded) {
    const float denom = v.z * v.z - r2, inv = 1.0 / denom;
    const float rx = rho * sqrt(max(0.0, v.x * v.x + denom));
    const float ry = rho * sqrt(max(0.0, v.y * v.y + denom));
    const float kx = u_slope.x * inv, ky = u_slope.y * inv;
    x0 = cx + (v.x * v.z - rx) * kx;
    x1 = cx + (v.x * v.z + rx) * kx;
    y0 = cy - (v.y * v.z + ry) * ky;
    y1 = cy - (v.y * v.z - ry) * ky;
    radius = max(rx * kx, ry * ky);
  }
  const bool in_depth = !(v.z + rho <= u_depth.x) && !(v.z - rho >= u_depth.y);
  const bool clipped = v.z - rho < u_depth.x || v.z + rho > u_depth.y || cut;
  const bool visible = min(x1, u_size.x) > max(x0, 0.0) && min(y1, u_size.y) > max(y0, 0.0);
  if (!(in_depth && visible)) return s;
  int level = 0;
  if (u_r_max > 0.0 && !cut) {
    int lr = 0;
    while (lr < u_max_level && radius > u_radius[lr]) ++lr;
    level = lr;
    if (d2 > r2) {
      int la = 0;
      while (la < u_max_level && r2 > u_sine2[la] * d2) ++la;
      level = min(lr, la);
    }
  }
  s.bucket = 2 * level + (clipped ? 1 : 0);
  const float inv = exp2(-float(level)), m = level_margin(level);
  const vec2 size = level_size(level);
  s.box = vec4(max(x0 * inv + m, 0.0), max(y0 * inv + m, 0.0), min(x1 * inv + m, size.x),
               min(y1 * inv + m, size.y));
  s.pairs = centres_in(s.box.x, s.box.z) * centres_in(s.box.y, s.box.w);
  s.pos_h = vec4(v, h);
  if (level > 0) {
    const float error_r = min(radius, rho / (u_kappa * sqrt(d2)));
    const float w = q / h / sqrt(d2);  // q²/(h² d²) without squaring q (masses of 10³³ g)
    s.error2 = eps2(error_r * inv) * w * w;
  }
  return s;
}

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
  float h = 1.0;
  bool in_view = false;
  if (live) {
    const vec4 p = part_pos_h[at];
    v = u_rot * p.xyz + ranges[lo].offset.xyz;
    h = widened_h(p.w, v.z);
    // The frustum and box tests take the smoothing length as stored (world_particles.h).
    in_view = meets_frustum(v, 2.0 * p.w) && !(u_box != 0 && outside_box(v, 2.0 * p.w));
  }
#if PASS == 0
  const float front = v.z - 2.0 * h, back = v.z + 2.0 * h;
  s_near[lane] = in_view ? max(front, back * u_near_ratio) : 1.0 / 0.0;
  s_far[lane] = in_view ? back : 0.0;
  s_kept[lane] = in_view ? 1u : 0u;
  barrier();
  for (uint w = 32; w > 0; w >>= 1) {
    if (lane < w) {
      s_near[lane] = min(s_near[lane], s_near[lane + w]);
      s_far[lane] = max(s_far[lane], s_far[lane + w]);
      s_kept[lane] += s_kept[lane + w];
    }
    barrier();
  }
  // Both are > 0 for a particle in view (its back is in front of the eye), so their bits order
  // as the values do.
  if (lane == 0 && s_kept[0] > 0u) {
    atomicMin(near_bits, floatBitsToUint(s_near[0]));
    atomicMax(far_bits, floatBitsToUint(s_far[0]));
    atomicAdd(kept, s_kept[0]);
  }
#else
  const float q = live ? part_mass_density[at].x : 0.0;
  const Splat s = place(v, h, q, in_view);
  if (lane < 2 * kMaxLevels) s_hist[lane] = 0u;
  barrier();
  uint local_slot = 0u;
  if (s.bucket >= 0) local_slot = atomicAdd(s_hist[s.bucket], 1u);
#if PASS == 1
  s_pairs[lane] = uint(s.pairs);
  s_error[lane] = s.error2;
  barrier();
  for (uint w = 32; w > 0; w >>= 1) {
    if (lane < w) {
      s_pairs[lane] += s_pairs[lane + w];
      s_error[lane] += s_error[lane + w];
    }
    barrier();
  }
  if (lane < 2 * kMaxLevels && s_hist[lane] > 0u) atomicAdd(bucket_count[lane], s_hist[lane]);
  if (lane == 0)
    partial[u_group_base + g] = uvec2(s_pairs[0], floatBitsToUint(s_error[0]));
#else
  barrier();
  if (lane < 2 * kMaxLevels && s_hist[lane] > 0u)
    s_base[lane] = atomicAdd(bucket_count[lane], s_hist[lane]);
  barrier();
  if (s.bucket >= 0) {
    const uint k = s_base[s.bucket] + local_slot;
    out_pos_h[k] = s.pos_h;
    out_box[k] = s.box;
    out_q[k] = q;
  }
#endif
#endif
}
