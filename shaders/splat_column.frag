#version 450
// Column mode: the exact line integral of one particle's kernel along the pixel-centre ray,
// clipped to [z_near, z_far] (runtime/core/line_integral.h):
//   full ray:   q · f(R/h) / h²,    clipped:  q · (g(R/h, u_far) − g(R/h, u_near)) / h²
// with R the perpendicular distance from the particle to the ray and u the ray coordinate (s = 0
// at the closest approach) of the near/far planes in units of h. Additive blending sums particles.
// CLIPPED (0/1): the variant for supports reaching outside [near, far] or, with a periodic box
// (u_box), outside the box: the segment is then [near, far] ∩ the ray's part inside the box.

uniform float u_scale;     // 2^level: base pixels per level pixel
uniform float u_margin;    // the level's margin in level pixels (column_splats.h's level_margin)
uniform vec2 u_base_size;  // W, H of the final image
uniform vec2 u_tan;        // tan_x, tan_y
uniform vec2 u_depth;      // z_near, z_far
uniform sampler1D u_full;     // f(b_i), b_i = 2i/(n-1), linear filtering
uniform sampler2D u_partial;  // g(b_r, u_c): x = u in [-2, 2] (cols), y = b in [0, 2] (rows)
uniform vec2 u_partial_size;  // cols, rows
uniform float u_full_size;    // n
uniform int u_box;             // 1: clip to the periodic box (runtime/core/periodic.h)
uniform vec3 u_box_origin;     // view-space position of the box's lower corner
uniform mat3 u_box_axes;       // columns: view-space directions of the world axes
uniform float u_box_size;      // L

flat in vec4 v_pos_h;
flat in float v_q;
layout(location = 0) out float o_column;

// Linear interpolation with texelFetch: full float weights (texture units may use 8 fractional
// bits) and, on llvmpipe, several times cheaper than the filtering sampler path.
float full_integral(float b) {
  const float x = b * 0.5 * (u_full_size - 1.0);  // b < 2 here, so x < n − 1
  const int i = int(x);
  const float a = texelFetch(u_full, i, 0).r, c = texelFetch(u_full, i + 1, 0).r;
  return a + (x - float(i)) * (c - a);
}

float partial_integral(float b, float u) {
  if (u <= -2.0) return 0.0;
  if (u >= 2.0) return full_integral(b);
  const vec2 tc = vec2((u + 2.0) * 0.25 * (u_partial_size.x - 1.0) + 0.5,
                       b * 0.5 * (u_partial_size.y - 1.0) + 0.5) / u_partial_size;
  return texture(u_partial, tc).r;
}

void main() {
  // gl_FragCoord.xy = level pixel centre (I + 1/2, J + 1/2); in base pixels that is
  // (I − m + 1/2)·2^L, m the margin: the "i + 1/2" of Camera::pixel_ray.
  const vec2 c = (gl_FragCoord.xy - u_margin) * u_scale;
  const vec3 d = vec3((2.0 * c.x / u_base_size.x - 1.0) * u_tan.x,
                      (1.0 - 2.0 * c.y / u_base_size.y) * u_tan.y, 1.0);
  const float len = length(d);
  const vec3 dir = d / len;
  const vec3 p = v_pos_h.xyz;
  const float h = v_pos_h.w;
  const float t = dot(p, dir);             // ray distance of the closest approach
  const float b = length(p - t * dir) / h;  // R / h
  if (b >= 2.0) discard;
#if CLIPPED
  float s_lo = u_depth.x * len, s_hi = u_depth.y * len;  // arc length along the ray
  if (u_box != 0) {
    // Slab test in box coordinates: o + s·e, o = −origin in box axes, e = dir in box axes.
    const vec3 o = -u_box_origin * u_box_axes, e = dir * u_box_axes;
    for (int a = 0; a < 3; ++a) {
      if (e[a] == 0.0) {
        if (o[a] < 0.0 || o[a] > u_box_size) discard;
        continue;
      }
      float ta = -o[a] / e[a], tb = (u_box_size - o[a]) / e[a];
      s_lo = max(s_lo, min(ta, tb));
      s_hi = min(s_hi, max(ta, tb));
    }
    if (s_hi <= s_lo) discard;
  }
  const float u_near = (s_lo - t) / h;
  const float u_far = (s_hi - t) / h;
  const float f = partial_integral(b, u_far) - partial_integral(b, u_near);
#else  // the whole support lies inside [near, far] (checked on the host)
  const float f = full_integral(b);
#endif
  o_column = v_q * f / (h * h);
}
